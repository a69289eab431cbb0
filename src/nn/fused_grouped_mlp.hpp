#pragma once
// Inference path of a grouped shared MLP (set conv, flow embedding, set upconv): the centres are processed in
// chunks, one chunk per task, so that the per-neighbour activations of a chunk stay in the core's cache and the
// whole level costs one parallel region instead of one per layer and op. Same math as the training path.

#include <ATen/core/Tensor.h>

#include "sceneflow/nn/shared_mlp.hpp"

namespace sceneflow::nn::detail {

/// relu(max_k MLP(relu(per_neighbour[b, idx[b,m,k]] + per_centre[b,m]))) -> [B,M,C_last], where the first
/// layer's linear map is already folded into per_neighbour [B,N,C0] and per_centre [B,M,C0] (see
/// grouped_first_layer.hpp). `mlp` must be outside training mode; no autograd graph is recorded.
at::Tensor fused_grouped_mlp(const SharedMlpImpl& mlp, const at::Tensor& per_neighbour,
                             const at::Tensor& per_centre, const at::Tensor& idx);

/// Whether fused_grouped_mlp() applies: eval mode, no gradient recording, CPU.
bool can_fuse_grouped_mlp(const SharedMlpImpl& mlp, const at::Tensor& like);

}  // namespace sceneflow::nn::detail
