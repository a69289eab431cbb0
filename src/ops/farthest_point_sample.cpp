#include "sceneflow/ops/farthest_point_sample.hpp"

#include "checks.hpp"
#include "op_kernels.hpp"

#include <ATen/ATen.h>

namespace sceneflow::ops {

namespace detail {
KernelTable<FarthestPointSampleKernel>& farthest_point_sample_kernels() {
  static KernelTable<FarthestPointSampleKernel> table;
  return table;
}
}  // namespace detail

at::Tensor farthest_point_sample(const at::Tensor& xyz, std::int64_t m) {
  constexpr const char* kOp = "farthest_point_sample";
  detail::check_coords(kOp, "xyz", xyz, "[B,N,3]");
  TORCH_CHECK(m >= 0, kOp, ": m must be >= 0, got ", m);
  const auto batch = xyz.size(0);
  const auto n = xyz.size(1);
  const auto index_options = xyz.options().dtype(at::kLong);
  if (batch == 0 || m == 0 || n == 0) return at::empty({batch, n == 0 ? 0 : m}, index_options);
  detail::check_finite_coords(kOp, "xyz", xyz);
  const auto points = xyz.detach().contiguous();
  return detail::dispatch(detail::farthest_point_sample_kernels(), points.device().type(),
                          &detail::aten_fallback::farthest_point_sample, points, m);
}

}  // namespace sceneflow::ops
