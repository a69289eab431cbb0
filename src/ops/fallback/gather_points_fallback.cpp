#include "../op_kernels.hpp"

#include <ATen/ATen.h>

namespace sceneflow::ops::detail::aten_fallback {

at::Tensor gather_points(const at::Tensor& features, const at::Tensor& idx) {
  const auto expanded = idx.unsqueeze(2).expand({idx.size(0), idx.size(1), features.size(2)});
  return features.gather(1, expanded);
}

at::Tensor gather_points_backward(const at::Tensor& grad_out, const at::Tensor& idx, std::int64_t n) {
  const auto expanded = idx.unsqueeze(2).expand({idx.size(0), idx.size(1), grad_out.size(2)});
  return at::zeros({grad_out.size(0), n, grad_out.size(2)}, grad_out.options()).scatter_add_(1, expanded, grad_out);
}

}  // namespace sceneflow::ops::detail::aten_fallback
