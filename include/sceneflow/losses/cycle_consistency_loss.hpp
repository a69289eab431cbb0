#pragma once
/// The (anchored) cycle-consistency loss of "Just Go with the Flow" (Eq. 3 and Section 3, "anchored cycle").

#include <ATen/core/Tensor.h>

namespace sceneflow::losses {

/// Anchors x̄' = λ·x̂' + (1 − λ)·y, the convex combination of the moved points x̂' [B,N,3] and their nearest
/// neighbours y [B,N,3] in frame 2; λ in [0,1]. λ = 1 gives x̂' itself (the plain, un-anchored cycle).
/// Differentiable w.r.t. `moved` (the gradient is scaled by λ).
at::Tensor anchor_points(const at::Tensor& moved, const at::Tensor& neighbours, double lambda);

/// Eq. 3 with means: mean over points of ||x̄'_i + d̄'_i − x_i||², where `start` [B,N,3] holds the points the
/// reverse pass started from (x̄' or x̂'), `reverse_flow` [B,N,3] the reverse flow g(start, X) and `origin`
/// [B,N,3] the frame-1 points x. Differentiable w.r.t. `start` and `reverse_flow`.
at::Tensor cycle_consistency_loss(const at::Tensor& start, const at::Tensor& reverse_flow, const at::Tensor& origin);

}  // namespace sceneflow::losses
