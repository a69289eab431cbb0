#pragma once
/// A shared MLP: per-point (1x1 convolution) layers, each linear + optional batch norm + optional ReLU, as
/// tf_util.conv2d/conv1d of the original (weights, biases, then BN, then ReLU).

#include <torch/nn/module.h>
#include <torch/nn/pimpl.h>

#include <cstdint>
#include <utility>
#include <vector>

namespace sceneflow::nn {

struct SharedMlpOptions {
  SharedMlpOptions(std::int64_t in_channels, std::vector<std::int64_t> channels)
      : in_channels_(in_channels), channels_(std::move(channels)) {}
  TORCH_ARG(std::int64_t, in_channels);
  /// Output width of each layer; at least one.
  TORCH_ARG(std::vector<std::int64_t>, channels);
  TORCH_ARG(bool, batch_norm) = true;
  /// ReLU after every layer (the original's default), or after none (the 3-channel output layer).
  TORCH_ARG(bool, relu) = true;
  TORCH_ARG(double, bn_momentum) = 0.1;
  TORCH_ARG(double, bn_eps) = 1e-3;
};

/// Parameters per layer i: conv{i}_weight [Cout,Cin], conv{i}_bias [Cout], and with batch norm bn{i}_weight
/// (gamma), bn{i}_bias (beta), buffers bn{i}_running_mean, bn{i}_running_var [Cout].
/// In eval mode batch norm is folded into the linear maps (same function, fewer passes over memory).
class SharedMlpImpl : public torch::nn::Module {
 public:
  explicit SharedMlpImpl(SharedMlpOptions options);

  /// Also makes the linear maps' biases before batch norm untrainable in training mode (requires_grad false):
  /// batch norm removes them, so their gradient is zero; in eval mode they count (with the running mean).
  void train(bool on = true) override;

  /// Xavier-uniform weights (TF's default initialiser in tf_util), zero biases, identity batch norm.
  void reset_parameters(at::Generator generator);

  /// x: [R, in_channels] -> [R, channels.back()], float32 or float64.
  at::Tensor forward(const at::Tensor& x);

  /// The linear map of layer 0 as applied in the current mode: (weight [C0,Cin], bias [C0]); batch norm is
  /// folded in when it is not in training mode. Lets a caller evaluate layer 0 in pieces (see set_conv.cpp).
  std::pair<at::Tensor, at::Tensor> first_layer_map() const;

  /// Finishes the MLP from z0 = x·W0ᵀ + b0 ([R, channels[0]], W0/b0 from first_layer_map()):
  /// the rest of layer 0 (batch norm in training mode, ReLU) and all later layers.
  /// `skip_last_relu` leaves out the final ReLU, for callers that max-pool first (ReLU commutes with max).
  /// `z0_activated`: the caller already applied layer 0's ReLU (allowed when first_layer_is_affine()).
  /// May overwrite z0.
  at::Tensor forward_from_first_linear(const at::Tensor& z0, bool skip_last_relu = false,
                                       bool z0_activated = false);

  /// forward_from_first_linear() followed by the max over each group of `neighbours` consecutive rows and the
  /// final ReLU: [R / neighbours, channels.back()]. In training mode the last batch norm is fused with the
  /// pooling, so the normalised per-neighbour rows are never stored.
  at::Tensor forward_from_first_linear_max_pool(const at::Tensor& z0, std::int64_t neighbours,
                                                bool z0_activated = false);

  /// True when layer 0 is affine + ReLU only in the current mode (no training-mode batch norm), so that a
  /// caller may fuse the ReLU into how it computes z0.
  bool first_layer_is_affine() const { return !(options_.batch_norm() && is_training()); }

  /// Effective linear map of layer i in the current mode (batch norm folded outside training).
  std::pair<at::Tensor, at::Tensor> layer_map(std::size_t i) const;

  std::size_t num_layers() const { return weights_.size(); }
  const SharedMlpOptions& options() const { return options_; }
  /// Batch-norm momentum (PyTorch convention) used from now on; lets a trainer follow a schedule.
  void set_bn_momentum(double momentum) { options_.bn_momentum(momentum); }

  at::Tensor& weight(std::size_t i) { return weights_.at(i); }
  at::Tensor& bias(std::size_t i) { return biases_.at(i); }
  at::Tensor& bn_weight(std::size_t i) { return gammas_.at(i); }
  at::Tensor& bn_bias(std::size_t i) { return betas_.at(i); }
  at::Tensor& running_mean(std::size_t i) { return means_.at(i); }
  at::Tensor& running_var(std::size_t i) { return vars_.at(i); }

 private:
  at::Tensor finish_layer(std::size_t i, const at::Tensor& z, bool relu);

  SharedMlpOptions options_;
  std::vector<at::Tensor> weights_, biases_, gammas_, betas_, means_, vars_;
};
TORCH_MODULE(SharedMlp);

}  // namespace sceneflow::nn
