#pragma once
/// FlowNet3D (Liu, Qi, Guibas, CVPR 2019) as in the original `model_concat_upsa`: set conv x2 on both frames
/// (shared weights), flow embedding, set conv x2 on frame 1, set upconv x3, feature propagation to every
/// frame-1 point, conv 128 + BN + ReLU, conv 3. Channels-last tensors throughout.

#include <torch/nn/module.h>
#include <torch/nn/pimpl.h>

#include "sceneflow/nn/feature_propagation.hpp"
#include "sceneflow/nn/flow_embedding.hpp"
#include "sceneflow/nn/flownet3d_options.hpp"
#include "sceneflow/nn/set_conv.hpp"
#include "sceneflow/nn/set_upconv.hpp"
#include "sceneflow/nn/shared_mlp.hpp"

namespace sceneflow::nn {

/// The output of FlowNet3DImpl::forward_parts.
struct FlowNet3DOutput {
  at::Tensor flow;        ///< [B,N1,3], gated when the model has a motion gate
  at::Tensor gate_logit;  ///< [B,N1]: the gate's logit (its sigmoid scaled the flow); undefined without a gate
};

class FlowNet3DImpl : public torch::nn::Module {
 public:
  /// Validates `options` (core::ConfigError naming the key) and initialises the weights from
  /// options.init_seed().
  explicit FlowNet3DImpl(FlowNet3DOptions options = {});

  /// pos1: [B,N1,3], pos2: [B,N2,3] float32 (or float64), N1 and N2 >= sa1.npoint; features1 [B,N1,F] and
  /// features2 [B,N2,F] with F = options.in_features, or undefined for zeros. Returns the flow [B,N1,3] of
  /// every frame-1 point. For inference call eval() and hold an at::NoGradGuard.
  at::Tensor forward(const at::Tensor& pos1, const at::Tensor& pos2, const at::Tensor& features1 = {},
                     const at::Tensor& features2 = {});

  /// forward() that also returns the motion gate's logits (for the objective's gate term).
  FlowNet3DOutput forward_parts(const at::Tensor& pos1, const at::Tensor& pos2, const at::Tensor& features1 = {},
                                const at::Tensor& features2 = {});

  /// Re-draws every weight (Xavier uniform, zero biases, identity batch norm) from `seed`. The motion gate, if
  /// any, starts open and equal for every point: zero weights, bias kGateOpenLogit.
  void reset_parameters(std::uint64_t seed);

  /// Batch-norm momentum of every layer from now on (PyTorch convention; see original_bn_momentum()).
  void set_bn_momentum(double momentum);

  /// Whether the motion gate's gradient reaches the shared features (training only). Off by default: the gate
  /// reads fc1's features detached, so that its cross-entropy does not reshape what the flow is computed from.
  void set_gate_shapes_features(bool on) { gate_shapes_features_ = on; }

  const FlowNet3DOptions& options() const { return options_; }

  SetConv sa1{nullptr}, sa2{nullptr};
  FlowEmbedding flow_embedding{nullptr};
  SetConv sa3{nullptr}, sa4{nullptr};
  SetUpConv up1{nullptr}, up2{nullptr}, up3{nullptr};
  FeaturePropagation fp{nullptr};
  SharedMlp fc1{nullptr};   ///< conv fc + BN + ReLU
  SharedMlp fc2{nullptr};   ///< conv 3, no BN, no activation
  SharedMlp gate{nullptr};  ///< with options.motion_gate: conv 1 on fc1's output, no BN, no activation

  /// The gate's initial logit: sigmoid(3) = 0.95, so a new gate starts by passing the flow almost unchanged.
  static constexpr double kGateOpenLogit = 3.0;

 private:
  FlowNet3DOptions options_;
  bool gate_shapes_features_ = false;
};
TORCH_MODULE(FlowNet3D);

}  // namespace sceneflow::nn
