#include "sceneflow/train/step_losses.hpp"

#include <ATen/ATen.h>
#include <torch/csrc/autograd/grad_mode.h>

#include "sceneflow/core/error.hpp"
#include "sceneflow/losses/self_supervised_loss.hpp"
#include "sceneflow/losses/supervised_loss.hpp"

namespace sceneflow::train {

namespace {

at::Tensor supervised_term(const ObjectiveConfig& objective, const at::Tensor& flow, const at::Tensor& truth,
                           const at::Tensor& mask) {
  switch (objective.supervised_loss) {
    case SupervisedLoss::kEpe:
      return losses::epe_loss(flow, truth, mask);
    case SupervisedLoss::kBerhu:
      return losses::berhu_loss(flow, truth, objective.berhu_threshold, mask);
    case SupervisedLoss::kSquared:
      break;
  }
  return losses::supervised_loss(flow, truth, mask);
}

// A rank's term of a data-parallel step: its mean scaled by its share of the global batch, so that the ranks'
// terms sum to the global batch's mean (a single process's share is 1 and leaves the term untouched).
at::Tensor shared(const at::Tensor& term, double share) {
  return !term.defined() || share == 1.0 ? term : term * share;
}

}  // namespace

double term_value(const at::Tensor& term) { return term.defined() ? term.item<double>() : 0.0; }

StepLosses compute_losses(nn::FlowNet3D& model, const Batch& batch, const ObjectiveConfig& objective,
                          const c10::Device& device, bool evaluate_all_terms) {
  // Batches are float32; a model trained in float64 gets them converted.
  const at::ScalarType dtype = model->parameters().front().scalar_type();
  const at::Tensor pos1 = batch.pos1.to(device, dtype);
  const at::Tensor pos2 = batch.pos2.to(device, dtype);
  const at::Tensor truth = batch.flow.defined() ? batch.flow.to(device, dtype) : at::Tensor();
  // Slots without labels are masked out of Eq. 1 (mixed batches), and so are points whose ground truth frame 2
  // cannot show (occluded or out of view: the pairs' "valid" label), as FlowNet3D masks FlyingThings3D's.
  at::Tensor mask = batch.labeled.defined() ? batch.labeled.to(device).unsqueeze(1).expand({pos1.size(0), pos1.size(1)})
                                            : at::Tensor();
  if (batch.valid.defined()) {
    const at::Tensor valid = batch.valid.to(device);
    mask = mask.defined() ? mask.logical_and(valid) : valid;
  }
  // The gate's logits of the first pass (the forward one, X to Y), for the gate term.
  // Colour features, where the batch has them: the moving points keep frame 1's colours, and the target frame
  // is pos2 (the forward pass) or pos1 (the cycle's reverse pass).
  const at::Tensor color1 = batch.color1.defined() ? batch.color1.to(device, dtype) : at::Tensor();
  const at::Tensor color2 = batch.color2.defined() ? batch.color2.to(device, dtype) : at::Tensor();
  at::Tensor gate_logit;
  const losses::FlowFunction g = [&](const at::Tensor& from, const at::Tensor& to) {
    nn::FlowNet3DOutput parts =
        model->forward_parts(from, to, color1, losses::target_features(to, pos2, color1, color2));
    if (!gate_logit.defined()) gate_logit = parts.gate_logit;
    return parts.flow;
  };
  const bool want_gate = objective.w_gate > 0;
  if (want_gate && !model->options().motion_gate()) {
    throw core::ConfigError("objective.w_gate", "the model has no motion gate (set model.motion_gate)");
  }
  const auto add_gate_term = [&](StepLosses& out) {
    if (!want_gate || !truth.defined()) return;
    out.gate = shared(losses::motion_gate_loss(gate_logit, truth, objective.gate_threshold, mask), batch.labeled_share);
    out.total = out.total + out.gate * objective.w_gate;
  };
  StepLosses out;
  if (objective.type == ObjectiveType::kSupervised) {
    if (!truth.defined()) throw core::Error("supervised objective: the batch has no ground-truth flow");
    out.flow = g(pos1, pos2);
    out.gate_logit = gate_logit;
    out.supervised = shared(supervised_term(objective, out.flow, truth, mask), batch.labeled_share);
    out.total = out.supervised;
    add_gate_term(out);
    if (evaluate_all_terms) {
      losses::SelfSupervisedLossOptions report = objective.self_supervised;
      report.evaluate_all_terms = true;
      at::NoGradGuard no_grad;
      const losses::SelfSupervisedLoss ss = losses::self_supervised_loss(g, pos1, pos2, report);
      out.nn = ss.nn.detach();
      out.cycle = ss.cycle.detach();
    }
    return out;
  }
  losses::SelfSupervisedLossOptions options = objective.self_supervised;
  options.evaluate_all_terms = evaluate_all_terms;
  const losses::SelfSupervisedLoss ss = losses::self_supervised_loss(g, pos1, pos2, options);
  out.flow = ss.forward_flow;
  out.gate_logit = gate_logit;
  out.nn = shared(ss.nn, batch.slot_share);
  out.cycle = shared(ss.cycle, batch.slot_share);
  out.total = shared(ss.total, batch.slot_share);
  if (truth.defined() && (objective.type == ObjectiveType::kMixed || evaluate_all_terms)) {
    out.supervised = shared(supervised_term(objective, out.flow, truth, mask), batch.labeled_share);
    if (objective.type == ObjectiveType::kMixed) {
      out.total = out.total + out.supervised * objective.w_supervised;
      add_gate_term(out);
    } else {
      out.supervised = out.supervised.detach();
    }
  }
  return out;
}

}  // namespace sceneflow::train
