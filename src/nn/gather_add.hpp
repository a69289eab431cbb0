#pragma once
// The grouped first layer's gather: out[b,m,k,:] = per_neighbour[b, idx[b,m,k], :] + per_centre[b,m,:], in one
// pass over the output (the largest tensor of a set-conv level), instead of a gather followed by an add.

#include <ATen/core/Tensor.h>

namespace sceneflow::nn::detail {

/// per_neighbour: [B,N,C], per_centre: [B,M,C] (same float dtype), idx: [B,M,K] int64 in [0,N).
/// Returns [B,M,K,C] contiguous; with `relu` the ReLU is applied on the fly (only when no gradient is
/// recorded). Differentiable w.r.t. per_neighbour (scatter-add) and per_centre (sum over K).
at::Tensor gather_add(const at::Tensor& per_neighbour, const at::Tensor& per_centre, const at::Tensor& idx,
                      bool relu);

}  // namespace sceneflow::nn::detail
