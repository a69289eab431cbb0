#pragma once

#include <ATen/core/Tensor.h>

namespace sceneflow::ops {

/// Three-nearest-neighbour inverse-distance interpolation (PointNet++ feature propagation).
/// targets: [B,n,3], sources: [B,m,3], source_features: [B,m,C]; all float32 or all float64, same device.
/// out[b,i,:] = sum_j w_j f[b,j,:] over the 3 nearest sources j (ties -> lower index) with
/// w_j = (1/max(d_j,1e-10)) / sum (1/max(d,1e-10)), d = Euclidean (not squared) distance, as the original.
/// m < 3 uses the m available; m == 0 (no sources) gives zeros. Returns [B,n,C] with the features' dtype.
/// Differentiable w.r.t. source_features only (coordinates are treated as constants, as the original).
at::Tensor three_interpolate(const at::Tensor& targets, const at::Tensor& sources, const at::Tensor& source_features);

}  // namespace sceneflow::ops
