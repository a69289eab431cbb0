#pragma once
/// Set-upconv layer (FlowNet3D Sec. 4.2, pointnet_up_sa_module): for each fine point, its k nearest coarse
/// points; MLP `mlp` on [coarse features, coarse xyz - fine xyz], max-pool, concatenate the fine level's skip
/// features, MLP `mlp2`.

#include <torch/nn/module.h>
#include <torch/nn/pimpl.h>

#include <cstdint>

#include "sceneflow/nn/flownet3d_options.hpp"
#include "sceneflow/nn/shared_mlp.hpp"

namespace sceneflow::nn {

class SetUpConvImpl : public torch::nn::Module {
 public:
  /// `coarse_channels`: features of the coarse level; `fine_channels`: skip features of the fine level
  /// (0: none).
  SetUpConvImpl(SetUpConvOptions options, std::int64_t coarse_channels, std::int64_t fine_channels,
                double bn_momentum, double bn_eps);

  /// fine_xyz: [B,n,3], coarse_xyz: [B,m,3], fine_features: [B,n,fine_channels] (undefined when 0),
  /// coarse_features: [B,m,coarse_channels]. Returns [B,n,mlp2.back()].
  at::Tensor forward(const at::Tensor& fine_xyz, const at::Tensor& coarse_xyz, const at::Tensor& fine_features,
                     const at::Tensor& coarse_features);

  /// Neighbourhoods idx [B,n,nsample] int64 into the coarse points.
  at::Tensor group(const at::Tensor& fine_xyz, const at::Tensor& coarse_xyz) const;

  /// The layer on given neighbourhoods.
  at::Tensor forward_grouped(const at::Tensor& fine_xyz, const at::Tensor& coarse_xyz,
                             const at::Tensor& fine_features, const at::Tensor& coarse_features,
                             const at::Tensor& idx);

  const SetUpConvOptions& options() const { return options_; }
  /// Layer-0 input columns: [coarse features (C2), coarse xyz - fine xyz (3)]; null when options.mlp is empty.
  SharedMlp mlp{nullptr};
  /// Input columns: [pooled (mlp.back() or C2 + 3), fine skip features (C1)].
  SharedMlp mlp2{nullptr};

 private:
  SetUpConvOptions options_;
  std::int64_t coarse_channels_;
  std::int64_t fine_channels_;
};
TORCH_MODULE(SetUpConv);

}  // namespace sceneflow::nn
