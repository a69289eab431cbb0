#pragma once

#include <ATen/core/Tensor.h>

namespace sceneflow::ops {

/// Gather rows: out[b,m,:] = features[b, idx[b,m], :].
/// features: [B,N,C] float32/float64; idx: [B,M] int64 with values in [0,N) (out of range is an error).
/// Returns [B,M,C] with features' dtype. Differentiable w.r.t. features (backward scatter-adds, so duplicate
/// indices accumulate).
at::Tensor gather_points(const at::Tensor& features, const at::Tensor& idx);

}  // namespace sceneflow::ops
