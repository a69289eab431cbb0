#include "sceneflow/nn/shared_mlp.hpp"

#include <ATen/ATen.h>

#include <cmath>
#include <string>

#include "batch_norm_relu.hpp"
#include "neighbour_max_pool.hpp"
#include "point_linear.hpp"
#include "sceneflow/core/error.hpp"
#include "sceneflow/nn/batch_norm_sync.hpp"

namespace sceneflow::nn {

SharedMlpImpl::SharedMlpImpl(SharedMlpOptions options) : options_(std::move(options)) {
  if (options_.channels().empty()) throw core::ConfigError("channels", "a shared MLP needs at least one layer");
  if (options_.in_channels() < 1) throw core::ConfigError("in_channels", "must be >= 1");
  std::int64_t in = options_.in_channels();
  for (std::size_t i = 0; i < options_.channels().size(); ++i) {
    const std::int64_t out = options_.channels()[i];
    if (out < 1) throw core::ConfigError("channels", "layer widths must be >= 1");
    const std::string id = std::to_string(i);
    weights_.push_back(register_parameter("conv" + id + "_weight", at::empty({out, in})));
    biases_.push_back(register_parameter("conv" + id + "_bias", at::zeros({out})));
    if (options_.batch_norm()) {
      gammas_.push_back(register_parameter("bn" + id + "_weight", at::ones({out})));
      betas_.push_back(register_parameter("bn" + id + "_bias", at::zeros({out})));
      means_.push_back(register_buffer("bn" + id + "_running_mean", at::zeros({out})));
      vars_.push_back(register_buffer("bn" + id + "_running_var", at::ones({out})));
    }
    in = out;
  }
  reset_parameters(at::detail::getDefaultCPUGenerator());
  train(is_training());
}

void SharedMlpImpl::train(bool on) {
  torch::nn::Module::train(on);
  // Training-mode batch norm removes every per-channel constant, so the loss does not depend on the bias of the
  // linear map before it: its gradient is zero. What backward computes for it is float32 rounding noise of the
  // batch-norm backward pass (Σ over all rows of terms that cancel), as large as 1e-2 here, which Adam, dividing
  // by its own magnitude, turns into steps of ±lr whose sign changes with the thread count or the number of
  // processes. So that bias is not trained in this mode (it keeps counting in eval mode, with the running mean).
  if (options_.batch_norm()) {
    for (auto& b : biases_) b.requires_grad_(!on);
  }
}

void SharedMlpImpl::reset_parameters(at::Generator generator) {
  at::NoGradGuard no_grad;
  for (std::size_t i = 0; i < weights_.size(); ++i) {
    // Glorot/Xavier uniform: fan_in = Cin, fan_out = Cout for a 1x1 kernel, as TF's xavier_initializer.
    const double fan_in = static_cast<double>(weights_[i].size(1));
    const double fan_out = static_cast<double>(weights_[i].size(0));
    const double limit = std::sqrt(6.0 / (fan_in + fan_out));
    weights_[i].uniform_(-limit, limit, generator);
    biases_[i].zero_();
    if (options_.batch_norm()) {
      gammas_[i].fill_(1.0);
      betas_[i].zero_();
      means_[i].zero_();
      vars_[i].fill_(1.0);
    }
  }
}

std::pair<at::Tensor, at::Tensor> SharedMlpImpl::layer_map(std::size_t i) const {
  if (!options_.batch_norm() || is_training()) return {weights_.at(i), biases_.at(i)};
  // BN(W x + b) = s ⊙ (W x + b - mean) + beta with s = gamma / sqrt(var + eps).
  const at::Tensor scale = gammas_[i] * at::rsqrt(vars_[i] + options_.bn_eps());
  return {weights_[i] * scale.unsqueeze(1), (biases_[i] - means_[i]) * scale + betas_[i]};
}

std::pair<at::Tensor, at::Tensor> SharedMlpImpl::first_layer_map() const { return layer_map(0); }

at::Tensor SharedMlpImpl::finish_layer(std::size_t i, const at::Tensor& z, bool relu) {
  at::Tensor out = z;
  if (options_.batch_norm() && is_training()) {
    if (z.device().is_cpu()) {
      return detail::batch_norm_relu(z, gammas_[i], betas_[i], means_[i], vars_[i], options_.bn_momentum(),
                                     options_.bn_eps(), relu);
    }
    TORCH_CHECK(current_batch_norm_sync() == nullptr,
                "synchronised batch norm runs on CPU tensors only; train with per-process batch-norm statistics "
                "(--bn-stats local) on ",
                z.device());
    out = at::batch_norm(z, gammas_[i], betas_[i], means_[i], vars_[i], /*training=*/true, options_.bn_momentum(),
                         options_.bn_eps(), /*cudnn_enabled=*/true);
    return relu ? at::relu_(out) : out;
  }
  // z is always a fresh temporary here, so the ReLU may run in place.
  return relu ? at::relu_(out) : out;
}

at::Tensor SharedMlpImpl::forward_from_first_linear(const at::Tensor& z0, bool skip_last_relu, bool z0_activated) {
  const std::size_t n = weights_.size();
  TORCH_CHECK(z0.dim() == 2 && z0.size(1) == weights_[0].size(0), "SharedMlp: first-layer input must be [R,",
              weights_[0].size(0), "], got ", z0.sizes());
  TORCH_CHECK(!z0_activated || first_layer_is_affine(), "SharedMlp: layer 0 cannot be pre-activated in training");
  at::Tensor x = z0_activated ? z0 : finish_layer(0, z0, options_.relu() && !(skip_last_relu && n == 1));
  for (std::size_t i = 1; i < n; ++i) {
    auto [w, b] = layer_map(i);
    x = finish_layer(i, detail::point_linear(x, w, b), options_.relu() && !(skip_last_relu && i + 1 == n));
  }
  return x;
}

at::Tensor SharedMlpImpl::forward_from_first_linear_max_pool(const at::Tensor& z0, std::int64_t neighbours,
                                                             bool z0_activated) {
  const std::size_t n = weights_.size();
  TORCH_CHECK(options_.relu(), "SharedMlp: max-pooling path needs ReLU layers");
  TORCH_CHECK(neighbours >= 1 && z0.dim() == 2 && z0.size(0) % neighbours == 0, "SharedMlp: rows must be groups of ",
              neighbours, ", got ", z0.sizes());
  const std::int64_t groups = z0.size(0) / neighbours;
  if (!(options_.batch_norm() && is_training() && z0.device().is_cpu()) || z0.size(0) < 2) {
    const at::Tensor h = forward_from_first_linear(z0, /*skip_last_relu=*/true, z0_activated);
    return at::relu(detail::neighbour_max_pool(h.view({groups, neighbours, h.size(1)})));
  }
  at::Tensor last = z0;  // pre-BN output of the last layer
  if (n > 1) {
    at::Tensor x = finish_layer(0, z0, true);
    for (std::size_t i = 1; i + 1 < n; ++i) {
      auto [w, b] = layer_map(i);
      x = finish_layer(i, detail::point_linear(x, w, b), true);
    }
    auto [w, b] = layer_map(n - 1);
    last = detail::point_linear(x, w, b);
  }
  return at::relu(detail::batch_norm_max_pool(last, gammas_[n - 1], betas_[n - 1], means_[n - 1], vars_[n - 1],
                                              options_.bn_momentum(), options_.bn_eps(), neighbours));
}

at::Tensor SharedMlpImpl::forward(const at::Tensor& x) {
  TORCH_CHECK(x.dim() == 2 && x.size(1) == options_.in_channels(), "SharedMlp: input must be [R,",
              options_.in_channels(), "], got ", x.sizes());
  auto [w, b] = first_layer_map();
  return forward_from_first_linear(detail::point_linear(x.contiguous(), w, b));
}

}  // namespace sceneflow::nn
