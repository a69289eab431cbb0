#pragma once
/// The nearest-neighbour loss of "Just Go with the Flow" (Eq. 2) and its neighbour search.

#include <ATen/core/Tensor.h>

namespace sceneflow::losses {

/// The nearest neighbour y_j of each moved point among the target points.
struct NearestNeighbours {
  at::Tensor points;  ///< [B,N,3] target's dtype: target[b, index[b,i]]; carries no gradient
  at::Tensor index;   ///< [B,N] int64
};

/// For moved points x̂' [B,N,3] and target points Y [B,M,3] (M >= 1, same dtype and device), the nearest
/// target point of each moved point (squared Euclidean; ties go to the lower index). The search is not
/// differentiable and the returned points are detached.
NearestNeighbours nearest_neighbours(const at::Tensor& moved, const at::Tensor& target);

/// Eq. 2 for given neighbours: mean over points of ||x̂'_i − y_j(i)||². moved, neighbours: [B,N,3].
/// Differentiable w.r.t. `moved` only (the neighbours are treated as constants).
at::Tensor squared_distance_loss(const at::Tensor& moved, const at::Tensor& neighbours);

/// Eq. 2: L_NN = mean over the N moved points x̂' = x + d̂ [B,N,3] of the squared distance to the nearest of
/// the target points [B,M,3] (the frame-2 points the network saw). The gradient flows through `moved`.
at::Tensor nearest_neighbour_loss(const at::Tensor& moved, const at::Tensor& target);

}  // namespace sceneflow::losses
