#include "sceneflow/losses/self_supervised_loss.hpp"

#include <ATen/ATen.h>
#include <torch/csrc/autograd/grad_mode.h>

#include <cmath>
#include <limits>

#include "sceneflow/core/error.hpp"
#include "sceneflow/losses/cycle_consistency_loss.hpp"
#include "sceneflow/losses/nearest_neighbour_loss.hpp"
#include "tensor_checks.hpp"

namespace sceneflow::losses {

SelfSupervisedLoss self_supervised_loss(const FlowFunction& flow, const at::Tensor& pos1, const at::Tensor& pos2,
                                        const SelfSupervisedLossOptions& options) {
  options.validate();
  detail::check_points(pos1, "pos1");
  detail::check_points(pos2, "pos2");
  TORCH_CHECK(pos1.size(0) == pos2.size(0), "pos2: expected batch size ", pos1.size(0), " (of pos1), got ",
              pos2.size(0));
  SelfSupervisedLoss out;
  out.forward_flow = flow(pos1, pos2);
  detail::check_points(out.forward_flow, "forward flow");
  detail::check_same(pos1, "pos1", out.forward_flow, "forward flow");

  if (!at::isfinite(out.forward_flow).all().item<bool>()) {
    // A diverged network: report non-finite terms (for the caller's guard) instead of searching
    // neighbours of NaN points.
    const at::Tensor nan = at::full({}, std::numeric_limits<double>::quiet_NaN(), pos1.options());
    out.total = nan;
    if (options.w_nn > 0 || options.evaluate_all_terms) out.nn = nan;
    if (options.w_cycle > 0 || options.evaluate_all_terms) out.cycle = nan;
    return out;
  }
  const at::Tensor moved = pos1 + out.forward_flow;  // x̂' = x + d̂
  const NearestNeighbours nn = nearest_neighbours(moved, pos2);
  const bool want_nn = options.w_nn > 0 || options.evaluate_all_terms;
  const bool want_cycle = options.w_cycle > 0 || options.evaluate_all_terms;
  if (want_nn) out.nn = squared_distance_loss(moved, nn.points);
  if (want_cycle) {
    // Anchored reverse pass (Section 3): start from x̄' and flow back onto X with the same network.
    const at::Tensor start = anchor_points(moved, nn.points, options.lambda);
    const at::Tensor reverse = flow(start, pos1);
    detail::check_points(reverse, "reverse flow");
    out.cycle = cycle_consistency_loss(start, reverse, pos1);
  }
  at::Tensor total = at::zeros({}, pos1.options());
  if (options.w_nn > 0) total = total + out.nn * options.w_nn;
  if (options.w_cycle > 0) total = total + out.cycle * options.w_cycle;
  out.total = total;
  // Terms computed only for reporting carry no gradient.
  if (options.w_nn == 0 && out.nn.defined()) out.nn = out.nn.detach();
  if (options.w_cycle == 0 && out.cycle.defined()) out.cycle = out.cycle.detach();
  return out;
}

const at::Tensor& target_features(const at::Tensor& to, const at::Tensor& pos2, const at::Tensor& features1,
                                  const at::Tensor& features2) {
  return to.is_same(pos2) ? features2 : features1;
}

}  // namespace sceneflow::losses
