#include "sceneflow/train/validation.hpp"

#include <ATen/ATen.h>
#include <torch/csrc/autograd/grad_mode.h>

#include <cmath>

#include "sceneflow/core/error.hpp"
#include "sceneflow/nn/motion_gate.hpp"
#include "sceneflow/train/step_losses.hpp"

namespace sceneflow::train {

namespace {

core::Points to_points(const at::Tensor& t) {
  const at::Tensor c = t.to(at::kCPU).to(at::kFloat).contiguous();
  core::Points p(c.size(0), 3);
  std::copy_n(c.data_ptr<float>(), c.numel(), p.data());
  return p;
}

}  // namespace

double ValidationResult::value(BestMetric metric) const { return metric == BestMetric::kEpe ? errors.epe() : loss; }

nlohmann::json ValidationResult::to_json() const {
  nlohmann::json j = {{"pairs", pairs}, {"loss", loss}, {"nn", nn}, {"cycle", cycle}};
  if (labeled_pairs > 0) {
    j["labeled_pairs"] = labeled_pairs;
    j["supervised"] = supervised;
    j["epe"] = errors.epe();
    j["zero_epe"] = zero_errors.epe();
    j["acc_strict"] = errors.acc_strict_rate();
    j["acc_relaxed"] = errors.acc_relaxed_rate();
    j["outliers"] = errors.outlier_rate();
    if (soft_errors) {
      j["gate_threshold"] = gate_threshold;
      j["epe_soft"] = soft_errors->epe();
    }
  }
  return j;
}

BestMetric resolve_best_metric(BestMetric metric, const ObjectiveConfig& objective, bool validation_labeled) {
  if (metric != BestMetric::kAuto) return metric;
  return objective.uses_labels() && validation_labeled ? BestMetric::kEpe : BestMetric::kLoss;
}

ValidationResult validate(nn::FlowNet3D& model, const ExampleSource& source, const ObjectiveConfig& objective,
                          std::int64_t batch_size, std::int64_t count, std::uint64_t seed, const c10::Device& device,
                          double gate_threshold, std::int64_t shard, std::int64_t shards,
                          const std::function<void(std::vector<double>&)>& sum) {
  const std::int64_t size = source.dataset().size();
  const std::int64_t n = count <= 0 ? size : std::min(count, size);
  const bool hard_gate = gate_threshold > 0.0;
  if (hard_gate && !model->options().motion_gate()) {
    throw core::ConfigError("schedule.val_gate_threshold", "the model has no motion gate");
  }
  const bool was_training = model->is_training();
  model->eval();
  at::NoGradGuard no_grad;
  ValidationResult r;
  r.gate_threshold = hard_gate ? gate_threshold : 0.0;
  if (hard_gate) r.soft_errors.emplace();
  double loss_sum = 0, nn_sum = 0, cycle_sum = 0, supervised_sum = 0;
  for (std::int64_t index = shard; index * batch_size < n; index += shards) {
    const Batch batch = source.batch(validation_plan(index, batch_size, n, seed), index);
    const StepLosses l = compute_losses(model, batch, objective, device, /*evaluate_all_terms=*/true);
    const auto b = static_cast<double>(batch.pos1.size(0));
    r.pairs += batch.pos1.size(0);
    loss_sum += term_value(l.total) * b;
    nn_sum += term_value(l.nn) * b;
    cycle_sum += term_value(l.cycle) * b;
    if (batch.flow.defined()) {
      const at::Tensor soft = l.flow.to(at::kCPU);
      const at::Tensor flow = hard_gate ? nn::hard_gated(soft, l.gate_logit, gate_threshold) : soft;
      std::int64_t labeled = 0;
      for (std::int64_t s = 0; s < batch.pos1.size(0); ++s) {
        if (!batch.labeled[s].item<bool>()) continue;
        ++labeled;
        const core::Points truth = to_points(batch.flow[s]);
        // Only the points whose ground truth frame 2 can show, as eval scores them.
        std::vector<std::uint8_t> valid;
        if (batch.valid.defined()) {
          const at::Tensor row = batch.valid[s].to(at::kByte).contiguous();
          valid.assign(row.data_ptr<std::uint8_t>(), row.data_ptr<std::uint8_t>() + row.numel());
        }
        const std::vector<std::uint8_t>* scored = valid.empty() ? nullptr : &valid;
        r.errors.add(metrics::flow_error_sums(to_points(flow[s]), truth, scored));
        if (hard_gate) r.soft_errors->add(metrics::flow_error_sums(to_points(soft[s]), truth, scored));
        r.zero_errors.add(metrics::flow_error_sums(core::Points::Zero(truth.rows(), 3), truth, scored));
      }
      r.labeled_pairs += labeled;
      supervised_sum += term_value(l.supervised) * static_cast<double>(labeled);
    }
  }
  if (sum) {
    std::vector<double> v = {static_cast<double>(r.pairs),
                             static_cast<double>(r.labeled_pairs),
                             loss_sum,
                             nn_sum,
                             cycle_sum,
                             supervised_sum};
    std::vector<metrics::FlowErrorSums*> reduced = {&r.errors, &r.zero_errors};
    if (r.soft_errors) reduced.push_back(&*r.soft_errors);
    for (metrics::FlowErrorSums* e : reduced) {
      v.insert(v.end(), {static_cast<double>(e->count), e->epe_sum, static_cast<double>(e->acc_strict),
                         static_cast<double>(e->acc_relaxed), static_cast<double>(e->outliers)});
    }
    sum(v);
    const auto count_at = [&v](std::size_t i) { return static_cast<std::int64_t>(std::llround(v[i])); };
    r.pairs = count_at(0);
    r.labeled_pairs = count_at(1);
    loss_sum = v[2];
    nn_sum = v[3];
    cycle_sum = v[4];
    supervised_sum = v[5];
    std::size_t i = 6;
    for (metrics::FlowErrorSums* e : reduced) {
      e->count = count_at(i);
      e->epe_sum = v[i + 1];
      e->acc_strict = count_at(i + 2);
      e->acc_relaxed = count_at(i + 3);
      e->outliers = count_at(i + 4);
      i += 5;
    }
  }
  if (r.pairs > 0) {
    r.loss = loss_sum / static_cast<double>(r.pairs);
    r.nn = nn_sum / static_cast<double>(r.pairs);
    r.cycle = cycle_sum / static_cast<double>(r.pairs);
  }
  if (r.labeled_pairs > 0) r.supervised = supervised_sum / static_cast<double>(r.labeled_pairs);
  if (was_training) model->train();
  return r;
}

}  // namespace sceneflow::train
