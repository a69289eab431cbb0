#pragma once

// Entry points of the autograd functions. The op files call these so that only src/ops/autograd/ includes the
// autograd headers. Inputs are checked and contiguous; empty sizes are allowed and keep the graph connected.

#include <ATen/core/Tensor.h>

namespace sceneflow::ops::detail {

/// features [B,N,C], idx [B,M] int64 in [0,N) -> [B,M,C]; backward scatter-adds into features.
at::Tensor gather_points_autograd(const at::Tensor& features, const at::Tensor& idx);

/// features [B,m,C], idx [B,n,K] int64 in [0,m), weight [B,n,K] (no grad) -> [B,n,C] = sum_k w * features[idx];
/// backward scatter-adds w * grad into features.
at::Tensor three_interpolate_autograd(const at::Tensor& features, const at::Tensor& idx, const at::Tensor& weight);

}  // namespace sceneflow::ops::detail
