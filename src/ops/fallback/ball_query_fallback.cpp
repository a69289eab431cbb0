#include "../op_kernels.hpp"

#include <ATen/ATen.h>

#include <algorithm>

namespace sceneflow::ops::detail::aten_fallback {

std::tuple<at::Tensor, at::Tensor> ball_query(const at::Tensor& xyz, const at::Tensor& centres, double radius,
                                              std::int64_t nsample) {
  const auto n = xyz.size(1);
  const auto dist2 = pairwise_squared_distances(centres, xyz);  // [B,M,N]
  // A scalar operand is converted to the tensor's dtype, so this compares with radius^2 rounded to the
  // coordinate dtype, as the kernel does.
  const auto inside = dist2 < radius * radius;
  // Points inside keep their index, the others get n; the nsample smallest keys are the first points in index
  // order (keys are distinct, so topk's tie order does not matter).
  const auto arange = at::arange(n, xyz.options().dtype(at::kLong)).view({1, 1, n});
  auto keys = at::where(inside, arange, at::full_like(arange, n));
  const auto take = std::min(nsample, n);
  auto first = std::get<0>(keys.topk(take, /*dim=*/2, /*largest=*/false, /*sorted=*/true));  // [B,M,take]
  if (take < nsample) {
    first = at::cat({first, at::full({first.size(0), first.size(1), nsample - take}, n, first.options())}, 2);
  }
  const auto count = inside.sum(2).clamp_max(nsample);  // [B,M] int64
  const auto slot = at::arange(nsample, first.options()).view({1, 1, nsample});
  const auto fill = at::where(count.unsqueeze(2) > 0, first.narrow(2, 0, 1), at::zeros_like(first.narrow(2, 0, 1)));
  auto idx = at::where(slot < count.unsqueeze(2), first, fill.expand_as(first));
  return {idx.contiguous(), count.contiguous()};
}

}  // namespace sceneflow::ops::detail::aten_fallback
