#pragma once
/// The periodic validation pass on held-out training scenes: the standard metrics on the points the network
/// saw where the pairs are labeled, and the label-free NN and cycle losses everywhere.

#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <vector>

#include "sceneflow/metrics/flow_metrics.hpp"
#include "sceneflow/nn/flownet3d.hpp"
#include "sceneflow/train/batch.hpp"
#include "sceneflow/train/train_config.hpp"

namespace sceneflow::train {

struct ValidationResult {
  std::int64_t pairs = 0;
  std::int64_t labeled_pairs = 0;
  metrics::FlowErrorSums errors;  ///< per point over the labeled pairs (under the hard gate, when one is set)
  /// With a hard gate (gate_threshold > 0): the same points scored for the soft gate, logged as `epe_soft`.
  std::optional<metrics::FlowErrorSums> soft_errors;
  double gate_threshold = 0.0;  ///< the hard gate the errors were scored under (0: none)
  /// The same points scored for a zero prediction (zero residual under ego compensation): the level a run
  /// must get below to have learned anything, logged as `zero_epe`.
  metrics::FlowErrorSums zero_errors;
  double loss = 0;                ///< the objective's total, mean over pairs
  double nn = 0;                  ///< L_NN, mean over pairs
  double cycle = 0;               ///< L_cycle (the objective's λ), mean over pairs
  double supervised = 0;          ///< L_gt, mean over labeled pairs

  /// The value that picks the best model (lower is better) for `metric`, resolved for this run.
  double value(BestMetric metric) const;
  nlohmann::json to_json() const;
};

/// Resolves BestMetric::kAuto: EPE when the objective uses labels and the validation pairs are labeled,
/// the loss otherwise.
BestMetric resolve_best_metric(BestMetric metric, const ObjectiveConfig& objective, bool validation_labeled);

/// Runs `model` in eval mode without gradients over the first `count` pairs of `source` (all when count <= 0
/// or larger), prepared with fixed seeds and no flip; restores the model's training mode afterwards.
/// With `gate_threshold` > 0 (a model with a motion gate) the errors are those of the flow under a hard gate,
/// zero wherever the gate is below the threshold, as infer::InferenceOptions::gate_threshold scores it; the
/// soft gate's are kept beside. Throws core::ConfigError for a threshold on a model without a gate.
/// In a data-parallel run each of `shards` ranks passes its `shard` and a `sum` (an all-reduce over the ranks):
/// the rank takes every shards-th validation batch and every rank returns the sums over all of them.
ValidationResult validate(nn::FlowNet3D& model, const ExampleSource& source, const ObjectiveConfig& objective,
                          std::int64_t batch_size, std::int64_t count, std::uint64_t seed, const c10::Device& device,
                          double gate_threshold = 0.0, std::int64_t shard = 0, std::int64_t shards = 1,
                          const std::function<void(std::vector<double>&)>& sum = {});

}  // namespace sceneflow::train
