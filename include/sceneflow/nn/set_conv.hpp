#pragma once
/// Set-conv layer (PointNet++ set abstraction, FlowNet3D Sec. 4.1): sample centres, group neighbours, apply a
/// shared MLP to [neighbour xyz - centre xyz, neighbour features] and max-pool (pointnet_sa_module).

#include <torch/nn/module.h>
#include <torch/nn/pimpl.h>

#include <cstdint>
#include <utility>

#include "sceneflow/nn/flownet3d_options.hpp"
#include "sceneflow/nn/shared_mlp.hpp"

namespace sceneflow::nn {

/// Centres and their features.
struct SetConvOutput {
  at::Tensor xyz;       ///< [B,M,3]
  at::Tensor features;  ///< [B,M,mlp.back()]
};

class SetConvImpl : public torch::nn::Module {
 public:
  /// `in_features`: channels of the input features (0: xyz only).
  SetConvImpl(SetConvOptions options, std::int64_t in_features, double bn_momentum, double bn_eps);

  /// xyz: [B,N,3]; features: [B,N,in_features] (undefined when in_features == 0); same float dtype.
  SetConvOutput forward(const at::Tensor& xyz, const at::Tensor& features);

  /// Farthest-point centres [B,M,3] and their neighbourhoods idx [B,M,nsample] int64 into xyz.
  std::pair<at::Tensor, at::Tensor> sample_and_group(const at::Tensor& xyz) const;

  /// The layer on given centres and neighbourhoods: [B,M,mlp.back()].
  at::Tensor forward_grouped(const at::Tensor& xyz, const at::Tensor& features, const at::Tensor& centres,
                             const at::Tensor& idx);

  const SetConvOptions& options() const { return options_; }
  std::int64_t in_features() const { return in_features_; }
  /// Layer-0 input columns: [relative xyz (3), features (in_features)], as the original.
  SharedMlp mlp{nullptr};

 private:
  SetConvOptions options_;
  std::int64_t in_features_;
};
TORCH_MODULE(SetConv);

}  // namespace sceneflow::nn
