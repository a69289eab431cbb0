#include "../op_kernels.hpp"

#include <ATen/ATen.h>

#include <limits>

namespace sceneflow::ops::detail::aten_fallback {

at::Tensor farthest_point_sample(const at::Tensor& xyz, std::int64_t m) {
  const auto batch = xyz.size(0);
  auto out = at::empty({batch, m}, xyz.options().dtype(at::kLong));
  auto min_dist2 = at::full({batch, xyz.size(1)}, std::numeric_limits<double>::infinity(), xyz.options());
  auto farthest = at::zeros({batch, 1}, out.options());  // the original op starts at index 0
  for (std::int64_t i = 0; i < m; ++i) {
    out.select(1, i).copy_(farthest.squeeze(1));
    const auto chosen = xyz.gather(1, farthest.unsqueeze(2).expand({batch, 1, 3}));  // [B,1,3]
    const auto dist2 = pairwise_squared_distances(chosen, xyz).squeeze(1);           // [B,N]
    min_dist2 = at::minimum(min_dist2, dist2);
    // argmax returns the first maximal index: ties go to the lowest index, and once every distance is 0 (all
    // points chosen, m > N) it keeps returning index 0.
    farthest = min_dist2.argmax(1, /*keepdim=*/true);
  }
  return out;
}

}  // namespace sceneflow::ops::detail::aten_fallback
