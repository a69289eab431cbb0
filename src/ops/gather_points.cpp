#include "sceneflow/ops/gather_points.hpp"

#include "autograd/autograd_functions.hpp"
#include "checks.hpp"
#include "op_kernels.hpp"

#include <ATen/ATen.h>

namespace sceneflow::ops {

namespace detail {
KernelTable<GatherPointsKernel>& gather_points_kernels() {
  static KernelTable<GatherPointsKernel> table;
  return table;
}
KernelTable<GatherPointsBackwardKernel>& gather_points_backward_kernels() {
  static KernelTable<GatherPointsBackwardKernel> table;
  return table;
}
}  // namespace detail

at::Tensor gather_points(const at::Tensor& features, const at::Tensor& idx) {
  constexpr const char* kOp = "gather_points";
  detail::check_features(kOp, "features", features, "[B,N,C]");
  detail::check_indices(kOp, "idx", idx, 2, "[B,M]");
  detail::check_same_batch(kOp, "idx", idx, "features", features);
  detail::check_same_device(kOp, "idx", idx, "features", features);
  detail::check_index_range(kOp, "idx", idx, features.size(1), "features");
  return detail::gather_points_autograd(features.contiguous(), idx.contiguous());
}

}  // namespace sceneflow::ops
