#include "../op_kernels.hpp"

#include <ATen/ATen.h>

namespace sceneflow::ops::detail {

at::Tensor pairwise_squared_distances(const at::Tensor& query, const at::Tensor& ref) {
  // Not at::cdist: its matrix-product formulation rounds differently, and exact ties (grid coordinates) must
  // compare equal here exactly as in the CPU kernels.
  const auto diff = query.unsqueeze(2) - ref.unsqueeze(1);  // [B,M,N,3]
  const auto dx = diff.select(3, 0);
  const auto dy = diff.select(3, 1);
  const auto dz = diff.select(3, 2);
  return dx * dx + dy * dy + dz * dz;
}

}  // namespace sceneflow::ops::detail
