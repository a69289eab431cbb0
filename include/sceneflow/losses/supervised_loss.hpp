#pragma once
/// The supervised scene-flow loss of "Just Go with the Flow" (Eq. 1).

#include <ATen/core/Tensor.h>

namespace sceneflow::losses {

/// Eq. 1: L_gt = mean over points of ||d*_i − d̂_i||².
/// predicted, truth: [B,N,3] float32/float64, same dtype and device. mask: undefined (every point counts) or
/// [B,N] of any numeric/bool dtype, non-zero = counted; the mean is over the counted points (0 when none is).
/// Returns a scalar tensor, differentiable w.r.t. `predicted`. Shape errors are c10::Error naming the argument.
at::Tensor supervised_loss(const at::Tensor& predicted, const at::Tensor& truth, const at::Tensor& mask = {});

/// The end-point-error form: mean over points of ||d*_i − d̂_i|| (the EPE3D metric itself, a robust norm
/// whose optimum is a median rather than a mean). The norm is taken as sqrt(||·||² + 1e-12) so that its
/// gradient stays finite at an exact match. Same arguments and mask rule as supervised_loss.
at::Tensor epe_loss(const at::Tensor& predicted, const at::Tensor& truth, const at::Tensor& mask = {});

/// The reverse Huber (berHu) form on the end-point error e_i = ||d*_i − d̂_i||: e_i where e_i ≤ c, and
/// (e_i² + c²) / (2c) above (continuous with a continuous gradient at c). Below c it pulls every point straight
/// to its target with unit force, so a mostly static residual can be exactly zero; above c it pulls like the
/// squared error, in proportion to the error, so large motions are learned first. c > 0 in metres.
at::Tensor berhu_loss(const at::Tensor& predicted, const at::Tensor& truth, double c, const at::Tensor& mask = {});

/// The motion gate's term: mean over points of the binary cross-entropy between sigmoid(logit_i) and
/// m_i = [||d*_i|| > threshold], i.e. −m_i·log σ(logit_i) − (1 − m_i)·log(1 − σ(logit_i)), computed from the
/// logits (stable for any logit). logit: [B,N]; truth: [B,N,3] of the same dtype and device; mask as above;
/// threshold > 0 in metres.
at::Tensor motion_gate_loss(const at::Tensor& logit, const at::Tensor& truth, double threshold,
                            const at::Tensor& mask = {});

}  // namespace sceneflow::losses
