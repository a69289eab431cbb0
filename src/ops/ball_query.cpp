#include "sceneflow/ops/ball_query.hpp"

#include "checks.hpp"
#include "op_kernels.hpp"

#include <ATen/ATen.h>

#include <cmath>

namespace sceneflow::ops {

namespace detail {
KernelTable<BallQueryKernel>& ball_query_kernels() {
  static KernelTable<BallQueryKernel> table;
  return table;
}
}  // namespace detail

std::tuple<at::Tensor, at::Tensor> ball_query(const at::Tensor& xyz, const at::Tensor& centres, double radius,
                                              std::int64_t nsample) {
  constexpr const char* kOp = "ball_query";
  detail::check_coords(kOp, "xyz", xyz, "[B,N,3]");
  detail::check_coords(kOp, "centres", centres, "[B,M,3]");
  detail::check_same_batch(kOp, "centres", centres, "xyz", xyz);
  detail::check_same_dtype(kOp, "centres", centres, "xyz", xyz);
  detail::check_same_device(kOp, "centres", centres, "xyz", xyz);
  TORCH_CHECK(std::isfinite(radius) && radius > 0, kOp, ": radius must be finite and > 0, got ", radius);
  TORCH_CHECK(nsample >= 1, kOp, ": nsample must be >= 1, got ", nsample);
  const auto batch = xyz.size(0);
  const auto n = xyz.size(1);
  const auto m = centres.size(1);
  const auto index_options = xyz.options().dtype(at::kLong);
  if (batch == 0 || m == 0) {
    return {at::empty({batch, m, nsample}, index_options), at::empty({batch, m}, index_options)};
  }
  if (n == 0) {
    // No point exists, so not even the "index 0" fill can be given: the neighbour dimension is empty.
    return {at::empty({batch, m, 0}, index_options), at::zeros({batch, m}, index_options)};
  }
  detail::check_finite_coords(kOp, "xyz", xyz);
  detail::check_finite_coords(kOp, "centres", centres);
  const auto points = xyz.detach().contiguous();
  const auto queries = centres.detach().contiguous();
  return detail::dispatch(detail::ball_query_kernels(), points.device().type(), &detail::aten_fallback::ball_query,
                          points, queries, radius, nsample);
}

}  // namespace sceneflow::ops
