#pragma once

// A small FlowNet3D configuration (same structure, fewer points and channels) for fast tests.

#include <ATen/ATen.h>

#include <cstdint>

#include "sceneflow/nn/flownet3d.hpp"
#include "sceneflow/nn/shared_mlp.hpp"

namespace sceneflow::test {

/// Works on clouds of >= 64 points.
inline nn::FlowNet3DOptions small_options() {
  nn::FlowNet3DOptions o;
  o.sa1(nn::SetConvOptions(64, 0.5, 8, {8, 8, 16}))
      .sa2(nn::SetConvOptions(32, 1.0, 8, {16, 16, 32}))
      .flow_embedding(nn::FlowEmbeddingOptions().nsample(16).mlp({32, 32}))
      .sa3(nn::SetConvOptions(16, 2.0, 4, {32, 32}))
      .sa4(nn::SetConvOptions(8, 4.0, 4, {32, 64}))
      .up1(nn::SetUpConvOptions(2.4, {}, {32}).nsample(4))
      .up2(nn::SetUpConvOptions(1.2, {32}, {32}).nsample(4))
      .up3(nn::SetUpConvOptions(0.6, {32}, {32}).nsample(4))
      .fp({32})
      .fc(16);
  return o;
}

/// Gives every batch-norm layer of `mlp` non-trivial statistics and affine terms, so that eval-mode folding
/// is exercised.
inline void randomize_batch_norm(nn::SharedMlpImpl& mlp, std::uint64_t seed) {
  if (!mlp.options().batch_norm()) return;
  at::NoGradGuard no_grad;
  at::manual_seed(seed);
  for (std::size_t i = 0; i < mlp.num_layers(); ++i) {
    mlp.bn_weight(i).uniform_(0.5, 1.5);
    mlp.bn_bias(i).uniform_(-0.2, 0.2);
    mlp.running_mean(i).uniform_(-0.3, 0.3);
    mlp.running_var(i).uniform_(0.5, 2.0);
    mlp.bias(i).uniform_(-0.1, 0.1);
  }
}

inline void randomize_batch_norm(nn::FlowNet3D& model, std::uint64_t seed) {
  for (const auto& child : model->modules(false)) {
    if (auto* mlp = child->as<nn::SharedMlpImpl>()) randomize_batch_norm(*mlp, seed++);
  }
}

}  // namespace sceneflow::test
