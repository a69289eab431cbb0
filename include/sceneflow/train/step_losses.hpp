#pragma once
/// The objective of one batch: the single place where a training step's loss is formed. A rank of a
/// data-parallel run gets its terms scaled by its share of the global batch (Batch::slot_share,
/// labeled_share), so that summing the ranks' terms and gradients gives the global batch's.

#include <ATen/core/Tensor.h>

#include "sceneflow/nn/flownet3d.hpp"
#include "sceneflow/train/batch.hpp"
#include "sceneflow/train/train_config.hpp"

namespace sceneflow::train {

/// Scalar loss terms; a term the objective does not compute is undefined.
struct StepLosses {
  at::Tensor total;       ///< what is minimised
  at::Tensor supervised;  ///< Eq. 1 over the labeled slots
  at::Tensor nn;          ///< Eq. 2
  at::Tensor cycle;       ///< Eq. 3, anchored unless λ = 1
  at::Tensor gate;        ///< the motion gate's term over the labeled slots (objective.w_gate > 0)
  at::Tensor flow;        ///< forward flow [B,N,3]
  at::Tensor gate_logit;  ///< the forward pass's motion-gate logits [B,N]; undefined without a gate
};

/// supervised:      total = L_gt(g(X,Y), d*)                 (batch.flow required)
/// self_supervised: total = w_nn·L_NN + w_cycle·L_cycle       (labels never looked at)
/// mixed:           total = w_nn·L_NN + w_cycle·L_cycle + w_supervised·L_gt over the labeled slots
/// and, with objective.w_gate > 0, + w_gate·(the motion gate's cross-entropy over the labeled slots).
/// With `evaluate_all_terms` every term the batch allows is computed (validation reports), the ones outside
/// the objective detached. The model runs in whatever mode (train/eval) and grad mode the caller set; the
/// batch is moved to `device`. Every term is scaled by the batch's share (a no-op in a single process).
StepLosses compute_losses(nn::FlowNet3D& model, const Batch& batch, const ObjectiveConfig& objective,
                          const c10::Device& device, bool evaluate_all_terms = false);

/// A scalar term's value, 0 for a term that was not computed (undefined).
double term_value(const at::Tensor& term);

}  // namespace sceneflow::train
