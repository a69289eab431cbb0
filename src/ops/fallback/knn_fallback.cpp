#include "../op_kernels.hpp"

#include <ATen/ATen.h>

#include <algorithm>

namespace sceneflow::ops::detail::aten_fallback {

std::tuple<at::Tensor, at::Tensor> knn(const at::Tensor& query, const at::Tensor& ref, std::int64_t k) {
  const auto n = ref.size(1);
  const auto dist2 = pairwise_squared_distances(query, ref);  // [B,M,N]
  // A stable sort keeps equal distances in index order (ties -> lower index); topk gives no such promise.
  const auto [sorted, order] = dist2.sort(/*stable=*/true, /*dim=*/2, /*descending=*/false);
  const auto take = std::min(k, n);
  auto d = sorted.narrow(2, 0, take);
  auto i = order.narrow(2, 0, take);
  if (take < k) {  // N < k: repeat the farthest neighbour found
    d = at::cat({d, d.narrow(2, take - 1, 1).expand({d.size(0), d.size(1), k - take})}, 2);
    i = at::cat({i, i.narrow(2, take - 1, 1).expand({i.size(0), i.size(1), k - take})}, 2);
  }
  return {d.contiguous(), i.contiguous()};
}

}  // namespace sceneflow::ops::detail::aten_fallback
