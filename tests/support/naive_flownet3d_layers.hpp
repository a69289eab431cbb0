#pragma once

// The FlowNet3D layers as the original writes them: concatenate the grouped pieces for every neighbour copy,
// then apply each 1x1 conv, batch norm and ReLU literally, then max-pool. Used (in float64) as the reference
// for the per-point projection and batch-norm folding of src/nn.

#include <ATen/ATen.h>

#include <cstdint>
#include <vector>

#include "sceneflow/nn/shared_mlp.hpp"

namespace sceneflow::test {

/// features [B,N,C] at idx [B,M,K] -> [B,M,K,C] (double), differentiable w.r.t. features.
inline at::Tensor naive_group(const at::Tensor& features, const at::Tensor& idx) {
  std::vector<at::Tensor> per_batch;
  for (std::int64_t b = 0; b < idx.size(0); ++b) {
    per_batch.push_back(features[b].to(at::kDouble).index_select(0, idx[b].reshape({-1})).view(
        {idx.size(1), idx.size(2), features.size(2)}));
  }
  return at::stack(per_batch, 0);
}

/// Applies `mlp` literally to x [..., Cin] (differentiable w.r.t. x and the parameters): z = x Wᵀ + b, then batch norm (batch statistics over all rows,
/// biased variance, when `training`; running statistics otherwise), then ReLU, layer by layer.
inline at::Tensor naive_mlp(nn::SharedMlpImpl& mlp, const at::Tensor& x, bool training) {
  at::Tensor h = x.to(at::kDouble);
  const auto lead = h.sizes().vec();
  h = h.reshape({-1, h.size(-1)});
  const double eps = mlp.options().bn_eps();
  for (std::size_t i = 0; i < mlp.num_layers(); ++i) {
    h = at::matmul(h, mlp.weight(i).to(at::kDouble).t()) + mlp.bias(i).to(at::kDouble);
    if (mlp.options().batch_norm()) {
      at::Tensor mean, var;
      if (training) {
        mean = h.mean(0);
        var = (h - mean).pow(2).mean(0);
      } else {
        mean = mlp.running_mean(i).to(at::kDouble);
        var = mlp.running_var(i).to(at::kDouble);
      }
      h = (h - mean) / at::sqrt(var + eps) * mlp.bn_weight(i).to(at::kDouble) +
          mlp.bn_bias(i).to(at::kDouble);
    }
    if (mlp.options().relu()) h = at::relu(h);
  }
  auto out_shape = lead;
  out_shape.back() = h.size(1);
  return h.reshape(out_shape);
}

/// Set conv: MLP on [neighbour xyz - centre xyz, neighbour features], max over K. -> [B,M,Cout]
inline at::Tensor naive_set_conv(nn::SharedMlpImpl& mlp, const at::Tensor& xyz, const at::Tensor& features,
                                 const at::Tensor& centres, const at::Tensor& idx, bool training) {
  const at::Tensor rel = naive_group(xyz, idx) - centres.to(at::kDouble).unsqueeze(2);
  std::vector<at::Tensor> parts{rel};
  if (features.defined()) parts.push_back(naive_group(features, idx));
  return std::get<0>(at::max(naive_mlp(mlp, at::cat(parts, 3), training), 2));
}

/// Flow embedding: MLP on [f2 (neighbour), f1 (centre), xyz2 - xyz1], max over K. -> [B,N1,Cout]
inline at::Tensor naive_flow_embedding(nn::SharedMlpImpl& mlp, const at::Tensor& xyz1, const at::Tensor& f1,
                                       const at::Tensor& xyz2, const at::Tensor& f2, const at::Tensor& idx,
                                       bool training) {
  const std::int64_t k = idx.size(2);
  const at::Tensor f1_tiled = f1.to(at::kDouble).unsqueeze(2).expand({-1, -1, k, -1});
  const at::Tensor diff = naive_group(xyz2, idx) - xyz1.to(at::kDouble).unsqueeze(2);
  const at::Tensor joined = at::cat({naive_group(f2, idx), f1_tiled, diff}, 3);
  return std::get<0>(at::max(naive_mlp(mlp, joined, training), 2));
}

/// Set upconv: [coarse features, coarse xyz - fine xyz] -> MLP (or nothing) -> max over K -> concat skip ->
/// MLP2. `mlp` may be null. -> [B,n,Cout]
inline at::Tensor naive_set_upconv(nn::SharedMlpImpl* mlp, nn::SharedMlpImpl& mlp2, const at::Tensor& fine_xyz,
                                   const at::Tensor& coarse_xyz, const at::Tensor& fine_features,
                                   const at::Tensor& coarse_features, const at::Tensor& idx, bool training) {
  const at::Tensor diff = naive_group(coarse_xyz, idx) - fine_xyz.to(at::kDouble).unsqueeze(2);
  at::Tensor h = at::cat({naive_group(coarse_features, idx), diff}, 3);
  if (mlp != nullptr) h = naive_mlp(*mlp, h, training);
  h = std::get<0>(at::max(h, 2));
  if (fine_features.defined()) h = at::cat({h, fine_features.to(at::kDouble)}, 2);
  return naive_mlp(mlp2, h, training);
}

}  // namespace sceneflow::test
