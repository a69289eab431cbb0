#include "sceneflow/losses/supervised_loss.hpp"

#include <ATen/ATen.h>

#include <cmath>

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

namespace {

// Mean of per-point values [B,N] over the points `mask` selects (all when undefined).
at::Tensor masked_mean(const at::Tensor& values, const at::Tensor& predicted, const at::Tensor& mask) {
  if (!mask.defined()) return values.mean();
  TORCH_CHECK(mask.dim() == 2 && mask.size(0) == predicted.size(0) && mask.size(1) == predicted.size(1),
              "mask: expected shape [B,N] = [", predicted.size(0), ",", predicted.size(1), "], got ", mask.sizes());
  TORCH_CHECK(mask.device() == predicted.device(), "mask: expected the device of predicted (", predicted.device(),
              "), got ", mask.device());
  const at::Tensor weight = mask.ne(0).to(predicted.scalar_type());
  return (values * weight).sum() / weight.sum().clamp_min(1.0);
}

at::Tensor end_point_errors(const at::Tensor& predicted, const at::Tensor& truth) {
  detail::check_points(predicted, "predicted");
  detail::check_points(truth, "truth");
  detail::check_same(predicted, "predicted", truth, "truth");
  return ((predicted - truth).pow(2).sum(2) + 1e-12).sqrt();
}

}  // namespace

at::Tensor epe_loss(const at::Tensor& predicted, const at::Tensor& truth, const at::Tensor& mask) {
  return masked_mean(end_point_errors(predicted, truth), predicted, mask);
}

at::Tensor berhu_loss(const at::Tensor& predicted, const at::Tensor& truth, double c, const at::Tensor& mask) {
  TORCH_CHECK(c > 0 && std::isfinite(c), "berhu_loss: c must be a finite number > 0, got ", c);
  const at::Tensor e = end_point_errors(predicted, truth);
  const at::Tensor quadratic = (e.pow(2) + c * c) / (2 * c);
  return masked_mean(at::where(e <= c, e, quadratic), predicted, mask);
}

at::Tensor motion_gate_loss(const at::Tensor& logit, const at::Tensor& truth, double threshold,
                            const at::Tensor& mask) {
  TORCH_CHECK(threshold > 0 && std::isfinite(threshold),
              "motion_gate_loss: threshold must be a finite number > 0, got ", threshold);
  detail::check_points(truth, "truth");
  TORCH_CHECK(logit.defined() && logit.dim() == 2 && logit.size(0) == truth.size(0) && logit.size(1) == truth.size(1),
              "logit: expected shape [B,N] = [", truth.size(0), ",", truth.size(1), "], got ",
              logit.defined() ? logit.sizes() : at::IntArrayRef{});
  TORCH_CHECK(logit.scalar_type() == truth.scalar_type() && logit.device() == truth.device(),
              "logit: expected the dtype and device of truth");
  const at::Tensor moving = truth.pow(2).sum(2).gt(threshold * threshold).to(logit.scalar_type());
  // −m·log σ(z) − (1 − m)·log(1 − σ(z)) = softplus(z) − m·z.
  const at::Tensor bce = at::softplus(logit) - moving * logit;
  return masked_mean(bce, truth, mask);
}

}  // namespace sceneflow::losses
