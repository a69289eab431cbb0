#pragma once
/// The motion gate as a decision rather than a scale: one rule for inference (`--gate-threshold`) and for
/// validation (`schedule.val_gate_threshold`), so that both score the same flow.

#include <ATen/core/Tensor.h>

namespace sceneflow::nn {

/// `flow` [B,N,3] (already scaled by the gate) where sigmoid(gate_logit) [B,N] is at least `threshold`, zero
/// elsewhere; same device and dtype as `flow`.
at::Tensor hard_gated(const at::Tensor& flow, const at::Tensor& gate_logit, double threshold);

}  // namespace sceneflow::nn
