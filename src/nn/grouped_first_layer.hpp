#pragma once
// Layer 0 of a grouped shared MLP evaluated per point instead of per neighbour copy.
//
// The original concatenates, for every centre m and neighbour k, pieces such as [neighbour features,
// centre features, neighbour xyz - centre xyz] and multiplies the K copies by W0. A linear map commutes with
// gathering, so W0·[f_j, g_m, x_j - c_m] = (Wf·f_j + Wx·x_j) + (Wg·g_m - Wx·c_m): project each point once,
// then gather the projections. For the flow embedding (64 neighbours x 256 points) this removes half of the
// layer's multiply-adds.

#include <ATen/core/Tensor.h>

#include <cstdint>
#include <utility>

#include "sceneflow/nn/shared_mlp.hpp"

namespace sceneflow::nn::detail {

/// Where each piece sits among the columns of W0 [Cout, Cin]; -1 when absent.
struct FirstLayerColumns {
  std::int64_t neighbour_features = -1;
  std::int64_t centre_features = -1;
  std::int64_t relative_xyz = -1;
};

/// z[b,m,k,:] = W0·[pieces of neighbour idx[b,m,k] and centre m] + b0, returned as [B*M*K, Cout].
/// w: [Cout,Cin], b: [Cout]; idx: [B,M,K] int64 into the N neighbour candidates;
/// neighbour_features [B,N,Cn] and centre_features [B,M,Cc] may be undefined (absent);
/// neighbour_xyz [B,N,3] and centre_xyz [B,M,3] are used when columns.relative_xyz >= 0.
/// `relu` applies ReLU on the fly (inference only; see gather_add).
at::Tensor grouped_first_layer(const at::Tensor& w, const at::Tensor& b, const at::Tensor& idx,
                               const at::Tensor& neighbour_features, const at::Tensor& centre_features,
                               const at::Tensor& neighbour_xyz, const at::Tensor& centre_xyz,
                               const FirstLayerColumns& columns, bool relu = false);

/// Whether a grouped layer may fuse layer 0's ReLU into grouped_first_layer (affine layer 0, no autograd).
bool can_fuse_first_relu(bool first_layer_is_affine);

/// The per-point pieces of layer 0: (per_neighbour [B,N,Cout] = Wn·f_j + Wx·x_j,
/// per_centre [B,M,Cout] = Wc·g_m - Wx·c_m + b0), so that z[b,m,k] = per_neighbour[b,idx] + per_centre[b,m].
std::pair<at::Tensor, at::Tensor> first_layer_projections(const at::Tensor& w, const at::Tensor& b,
                                                          std::int64_t batch, std::int64_t centres,
                                                          const at::Tensor& neighbour_features,
                                                          const at::Tensor& centre_features,
                                                          const at::Tensor& neighbour_xyz,
                                                          const at::Tensor& centre_xyz,
                                                          const FirstLayerColumns& columns);

/// A whole grouped level: relu(max_k mlp(pieces of neighbour idx[b,m,k] and centre m)) -> [B,M,C_last].
/// Inference (eval, no autograd) takes the chunked path of fused_grouped_mlp.hpp; otherwise layer-wise ops
/// with autograd. Arguments as grouped_first_layer().
at::Tensor grouped_mlp_max_pool(SharedMlpImpl& mlp, const at::Tensor& idx, const at::Tensor& neighbour_features,
                                const at::Tensor& centre_features, const at::Tensor& neighbour_xyz,
                                const at::Tensor& centre_xyz, const FirstLayerColumns& columns);

}  // namespace sceneflow::nn::detail
