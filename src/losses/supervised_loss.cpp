#include "sceneflow/losses/supervised_loss.hpp"

#include <ATen/ATen.h>

#include "tensor_checks.hpp"

namespace sceneflow::losses {

at::Tensor supervised_loss(const at::Tensor& predicted, const at::Tensor& truth, const at::Tensor& mask) {
  detail::check_points(predicted, "predicted");
  detail::check_points(truth, "truth");
  detail::check_same(predicted, "predicted", truth, "truth");
  const at::Tensor diff = predicted - truth;
  if (!mask.defined()) return detail::mean_squared_norm(diff);
  TORCH_CHECK(mask.dim() == 2 && mask.size(0) == predicted.size(0) && mask.size(1) == predicted.size(1),
              "mask: expected shape [B,N] = [", predicted.size(0), ",", predicted.size(1), "], got ", mask.sizes());
  TORCH_CHECK(mask.device() == predicted.device(), "mask: expected the device of predicted (", predicted.device(),
              "), got ", mask.device());
  const at::Tensor weight = mask.ne(0).to(predicted.scalar_type());
  // clamp_min keeps an all-zero mask at 0 instead of 0/0.
  return (diff.pow(2).sum(2) * weight).sum() / weight.sum().clamp_min(1.0);
}

at::Tensor epe_loss(const at::Tensor& predicted, const at::Tensor& truth, const at::Tensor& mask) {
  detail::check_points(predicted, "predicted");
  detail::check_points(truth, "truth");
  detail::check_same(predicted, "predicted", truth, "truth");
  const at::Tensor norm = ((predicted - truth).pow(2).sum(2) + 1e-12).sqrt();
  if (!mask.defined()) return norm.mean();
  TORCH_CHECK(mask.dim() == 2 && mask.size(0) == predicted.size(0) && mask.size(1) == predicted.size(1),
              "mask: expected shape [B,N] = [", predicted.size(0), ",", predicted.size(1), "], got ", mask.sizes());
  TORCH_CHECK(mask.device() == predicted.device(), "mask: expected the device of predicted (", predicted.device(),
              "), got ", mask.device());
  const at::Tensor weight = mask.ne(0).to(predicted.scalar_type());
  return (norm * weight).sum() / weight.sum().clamp_min(1.0);
}

}  // namespace sceneflow::losses
