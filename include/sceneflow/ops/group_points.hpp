#pragma once

#include <ATen/core/Tensor.h>

namespace sceneflow::ops {

/// Group neighbourhoods: out[b,m,k,:] = features[b, idx[b,m,k], :].
/// features: [B,N,C] float32/float64; idx: [B,M,K] int64 with values in [0,N) (out of range is an error).
/// Returns [B,M,K,C] with features' dtype. Differentiable w.r.t. features (backward scatter-adds).
at::Tensor group_points(const at::Tensor& features, const at::Tensor& idx);

}  // namespace sceneflow::ops
