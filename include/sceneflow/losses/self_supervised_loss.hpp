#pragma once
/// The self-supervised objective of "Just Go with the Flow": L = w_nn·L_NN + w_cycle·L_cycle, with the
/// anchored reverse pass run through the same flow network.

#include <ATen/core/Tensor.h>

#include <functional>
#include <string>

namespace sceneflow::losses {

/// A scene-flow estimator g: (from [B,N1,3], to [B,N2,3]) -> flow [B,N1,3] of the `from` points.
using FlowFunction = std::function<at::Tensor(const at::Tensor& from, const at::Tensor& to)>;

struct SelfSupervisedLossOptions {
  double w_nn = 1.0;     ///< weight of L_NN (Eq. 2); 0 switches the term off
  double w_cycle = 1.0;  ///< weight of L_cycle (Eq. 3); 0 switches the term (and the reverse pass) off
  double lambda = 0.5;   ///< anchor weight λ in [0,1]; 1 is the plain cycle of Eq. 3
  /// Also compute the terms whose weight is 0 (detached from the total), e.g. for validation reports.
  bool evaluate_all_terms = false;

  /// Throws core::ConfigError naming "<prefix>.w_nn" etc. for negative or non-finite weights, λ outside
  /// [0,1], or both weights 0.
  void validate(const std::string& prefix = "objective") const;
};

/// The loss terms of one batch. Every tensor is a scalar; a term that was not computed is undefined.
struct SelfSupervisedLoss {
  at::Tensor total;         ///< w_nn·nn + w_cycle·cycle (only the weighted, enabled terms)
  at::Tensor nn;            ///< L_NN
  at::Tensor cycle;         ///< L_cycle (anchored unless λ = 1)
  at::Tensor forward_flow;  ///< d̂ = g(X, Y) [B,N1,3]
};

/// Runs the forward pass d̂ = g(X, Y) on pos1 = X [B,N1,3] and pos2 = Y [B,N2,3], the nearest-neighbour term
/// on x̂' = X + d̂ against Y, and, when the cycle term is on, the reverse pass d̄' = g(x̄', X) from the
/// anchors x̄' = λ·x̂' + (1 − λ)·NN_Y(x̂'), with L_cycle = mean ||x̄' + d̄' − X||². Gradients flow through both
/// passes, including the forward prediction inside the anchors; the neighbour search carries none.
/// All terms are means over points, so the default weights 1 and 1 balance them (the authors' code takes
/// means; Eq. 3 of the paper writes a sum). A non-finite forward flow gives NaN terms (no neighbour search).
SelfSupervisedLoss self_supervised_loss(const FlowFunction& flow, const at::Tensor& pos1, const at::Tensor& pos2,
                                        const SelfSupervisedLossOptions& options = {});

/// The features of the frame a FlowFunction call of self_supervised_loss flows onto: `features2` when `to` is
/// pos2 (the forward pass), else `features1` (the reverse pass onto X, whose moved points keep frame 1's
/// features). Undefined features (zeros) stay undefined.
const at::Tensor& target_features(const at::Tensor& to, const at::Tensor& pos2, const at::Tensor& features1,
                                  const at::Tensor& features2);

}  // namespace sceneflow::losses
