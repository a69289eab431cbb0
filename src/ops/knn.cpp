#include "sceneflow/ops/knn.hpp"

#include "checks.hpp"
#include "op_kernels.hpp"

#include <ATen/ATen.h>

namespace sceneflow::ops {

namespace detail {
KernelTable<KnnKernel>& knn_kernels() {
  static KernelTable<KnnKernel> table;
  return table;
}
}  // namespace detail

std::tuple<at::Tensor, at::Tensor> knn(const at::Tensor& query, const at::Tensor& ref, std::int64_t k) {
  constexpr const char* kOp = "knn";
  detail::check_coords(kOp, "query", query, "[B,M,3]");
  detail::check_coords(kOp, "ref", ref, "[B,N,3]");
  detail::check_same_batch(kOp, "ref", ref, "query", query);
  detail::check_same_dtype(kOp, "ref", ref, "query", query);
  detail::check_same_device(kOp, "ref", ref, "query", query);
  TORCH_CHECK(k >= 1, kOp, ": k must be >= 1, got ", k);
  const auto batch = query.size(0);
  const auto m = query.size(1);
  const auto n = ref.size(1);
  if (batch == 0 || m == 0 || n == 0) {
    const auto slots = n == 0 ? 0 : k;  // without reference points there is no neighbour to repeat
    return {at::empty({batch, m, slots}, query.options()),
            at::empty({batch, m, slots}, query.options().dtype(at::kLong))};
  }
  detail::check_finite_coords(kOp, "query", query);
  detail::check_finite_coords(kOp, "ref", ref);
  const auto queries = query.detach().contiguous();
  const auto points = ref.detach().contiguous();
  return detail::dispatch(detail::knn_kernels(), points.device().type(), &detail::aten_fallback::knn, queries, points,
                          k);
}

}  // namespace sceneflow::ops
