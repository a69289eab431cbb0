#include "sceneflow/ops/group_points.hpp"

#include "autograd/autograd_functions.hpp"
#include "checks.hpp"

#include <ATen/ATen.h>

namespace sceneflow::ops {

// Grouping is a gather over the M*K rows of idx, so it shares the gather kernels and their backward; only the
// contract (and its messages) differ.
at::Tensor group_points(const at::Tensor& features, const at::Tensor& idx) {
  constexpr const char* kOp = "group_points";
  detail::check_features(kOp, "features", features, "[B,N,C]");
  detail::check_indices(kOp, "idx", idx, 3, "[B,M,K]");
  detail::check_same_batch(kOp, "idx", idx, "features", features);
  detail::check_same_device(kOp, "idx", idx, "features", features);
  detail::check_index_range(kOp, "idx", idx, features.size(1), "features");
  const auto batch = idx.size(0);
  const auto m = idx.size(1);
  const auto k = idx.size(2);
  const auto rows = idx.contiguous().view({batch, m * k});
  return detail::gather_points_autograd(features.contiguous(), rows).view({batch, m, k, features.size(2)});
}

}  // namespace sceneflow::ops
