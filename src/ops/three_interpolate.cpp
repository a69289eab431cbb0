#include "sceneflow/ops/three_interpolate.hpp"

#include "autograd/autograd_functions.hpp"
#include "checks.hpp"
#include "op_kernels.hpp"

#include <ATen/ATen.h>

#include <algorithm>

namespace sceneflow::ops {

namespace detail {
KernelTable<ThreeInterpolateKernel>& three_interpolate_kernels() {
  static KernelTable<ThreeInterpolateKernel> table;
  return table;
}
KernelTable<ThreeInterpolateBackwardKernel>& three_interpolate_backward_kernels() {
  static KernelTable<ThreeInterpolateBackwardKernel> table;
  return table;
}

KernelTable<InverseDistanceWeightsKernel>& inverse_distance_weights_kernels() {
  static KernelTable<InverseDistanceWeightsKernel> table;
  return table;
}
}  // namespace detail

at::Tensor three_interpolate(const at::Tensor& targets, const at::Tensor& sources, const at::Tensor& source_features) {
  constexpr const char* kOp = "three_interpolate";
  detail::check_coords(kOp, "targets", targets, "[B,n,3]");
  detail::check_coords(kOp, "sources", sources, "[B,m,3]");
  detail::check_features(kOp, "source_features", source_features, "[B,m,C]");
  detail::check_same_batch(kOp, "sources", sources, "targets", targets);
  detail::check_same_batch(kOp, "source_features", source_features, "targets", targets);
  TORCH_CHECK(source_features.size(1) == sources.size(1), kOp, ": source_features has ", source_features.size(1),
              " points but sources has ", sources.size(1));
  detail::check_same_dtype(kOp, "sources", sources, "targets", targets);
  detail::check_same_dtype(kOp, "source_features", source_features, "targets", targets);
  detail::check_same_device(kOp, "sources", sources, "targets", targets);
  detail::check_same_device(kOp, "source_features", source_features, "targets", targets);
  const auto batch = targets.size(0);
  const auto n = targets.size(1);
  const auto m = sources.size(1);
  const auto features = source_features.contiguous();
  const auto index_options = targets.options().dtype(at::kLong);
  if (batch == 0 || n == 0 || m == 0) {
    // No sources: nothing to interpolate from, so the features are zero (and so is their gradient).
    const auto k = std::min<std::int64_t>(3, m);
    return detail::three_interpolate_autograd(features, at::zeros({batch, n, k}, index_options),
                                              at::zeros({batch, n, k}, features.options()));
  }
  detail::check_finite_coords(kOp, "targets", targets);
  detail::check_finite_coords(kOp, "sources", sources);
  const auto queries = targets.detach().contiguous();
  const auto points = sources.detach().contiguous();
  const auto k = std::min<std::int64_t>(3, m);
  const auto [dist2, idx] =
      detail::dispatch(detail::knn_kernels(), points.device().type(), &detail::aten_fallback::knn, queries, points, k);
  const auto weight = detail::dispatch(detail::inverse_distance_weights_kernels(), points.device().type(),
                                       &detail::aten_fallback::inverse_distance_weights, dist2);
  return detail::three_interpolate_autograd(features, idx, weight);
}

}  // namespace sceneflow::ops
