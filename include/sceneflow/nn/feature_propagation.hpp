#pragma once
/// Feature propagation (PointNet++ pointnet_fp_module): inverse-distance three-NN interpolation of the coarse
/// features onto the fine points, concatenated with the fine features, then a shared MLP.

#include <torch/nn/module.h>
#include <torch/nn/pimpl.h>

#include <cstdint>
#include <vector>

#include "sceneflow/nn/shared_mlp.hpp"

namespace sceneflow::nn {

class FeaturePropagationImpl : public torch::nn::Module {
 public:
  FeaturePropagationImpl(std::vector<std::int64_t> mlp, std::int64_t coarse_channels, std::int64_t fine_channels,
                         double bn_momentum, double bn_eps);

  /// fine_xyz: [B,n,3], coarse_xyz: [B,m,3], fine_features: [B,n,fine_channels] (undefined when 0),
  /// coarse_features: [B,m,coarse_channels]. Returns [B,n,mlp.back()].
  at::Tensor forward(const at::Tensor& fine_xyz, const at::Tensor& coarse_xyz, const at::Tensor& fine_features,
                     const at::Tensor& coarse_features);

  /// Input columns: [interpolated coarse features (C2), fine features (C1)].
  SharedMlp mlp{nullptr};

 private:
  std::int64_t coarse_channels_;
  std::int64_t fine_channels_;
};
TORCH_MODULE(FeaturePropagation);

}  // namespace sceneflow::nn
