#pragma once
/// Flow embedding layer (FlowNet3D Sec. 4.1, pointnet_diff_sa_module with corr_func 'concat'): for each
/// frame-1 point, its k nearest frame-2 points; a shared MLP on [f2 (neighbour), f1 (centre), xyz2 - xyz1]
/// (the original's column order), max-pooled over the neighbours.

#include <torch/nn/module.h>
#include <torch/nn/pimpl.h>

#include <cstdint>

#include "sceneflow/nn/flownet3d_options.hpp"
#include "sceneflow/nn/shared_mlp.hpp"

namespace sceneflow::nn {

class FlowEmbeddingImpl : public torch::nn::Module {
 public:
  /// `channels`: feature channels of each frame at this level (both frames share the set-conv weights).
  FlowEmbeddingImpl(FlowEmbeddingOptions options, std::int64_t channels, double bn_momentum, double bn_eps);

  /// xyz1: [B,N1,3], f1: [B,N1,C]; xyz2: [B,N2,3], f2: [B,N2,C]. Returns [B,N1,mlp.back()].
  at::Tensor forward(const at::Tensor& xyz1, const at::Tensor& f1, const at::Tensor& xyz2, const at::Tensor& f2);

  /// Neighbourhoods idx [B,N1,nsample] int64 into frame 2.
  at::Tensor group(const at::Tensor& xyz1, const at::Tensor& xyz2) const;

  /// The layer on given neighbourhoods.
  at::Tensor forward_grouped(const at::Tensor& xyz1, const at::Tensor& f1, const at::Tensor& xyz2,
                             const at::Tensor& f2, const at::Tensor& idx);

  const FlowEmbeddingOptions& options() const { return options_; }
  std::int64_t channels() const { return channels_; }
  /// Layer-0 input columns: [f2 (C), f1 (C), xyz2 - xyz1 (3)].
  SharedMlp mlp{nullptr};

 private:
  FlowEmbeddingOptions options_;
  std::int64_t channels_;
};
TORCH_MODULE(FlowEmbedding);

}  // namespace sceneflow::nn
