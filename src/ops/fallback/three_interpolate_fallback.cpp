#include "../op_kernels.hpp"

#include <ATen/ATen.h>

namespace sceneflow::ops::detail::aten_fallback {

at::Tensor three_interpolate(const at::Tensor& features, const at::Tensor& idx, const at::Tensor& weight) {
  const auto batch = idx.size(0);
  const auto n = idx.size(1);
  const auto k = idx.size(2);
  const auto channels = features.size(2);
  const auto rows = idx.reshape({batch, n * k, 1}).expand({batch, n * k, channels});
  const auto neighbours = features.gather(1, rows).view({batch, n, k, channels});
  return (neighbours * weight.unsqueeze(3)).sum(2);
}

at::Tensor three_interpolate_backward(const at::Tensor& grad_out, const at::Tensor& idx, const at::Tensor& weight,
                                      std::int64_t m) {
  const auto batch = idx.size(0);
  const auto n = idx.size(1);
  const auto k = idx.size(2);
  const auto channels = grad_out.size(2);
  const auto rows = idx.reshape({batch, n * k, 1}).expand({batch, n * k, channels});
  const auto contributions = (grad_out.unsqueeze(2) * weight.unsqueeze(3)).reshape({batch, n * k, channels});
  return at::zeros({batch, m, channels}, grad_out.options()).scatter_add_(1, rows, contributions);
}

at::Tensor inverse_distance_weights(const at::Tensor& dist2) {
  // Euclidean distance, clamped as the original (1e-10), so a target on top of a source takes its features.
  const auto reciprocal = dist2.sqrt().clamp_min(1e-10).reciprocal();
  return reciprocal / reciprocal.sum(-1, /*keepdim=*/true);
}

}  // namespace sceneflow::ops::detail::aten_fallback
