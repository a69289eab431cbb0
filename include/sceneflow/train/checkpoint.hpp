#pragma once
/// Training checkpoints: model weights, optimiser state, step, random-generator states, accumulated log
/// sums and the run's config in one file, written atomically (temporary file + rename) so that a kill at any
/// moment leaves either the previous checkpoint or the new one, never a partial file.

#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <string>

#include "sceneflow/nn/flownet3d.hpp"

namespace torch::optim {
class Optimizer;
}  // namespace torch::optim

namespace sceneflow::train {

/// The format tag and version stored in every checkpoint.
inline constexpr const char* kCheckpointFormat = "sceneflow.checkpoint";
inline constexpr int kCheckpointVersion = 1;

/// Everything of the training loop besides weights and optimiser that a resumed run needs.
struct TrainState {
  std::int64_t step = 0;       ///< steps completed
  std::int64_t best_step = 0;  ///< step of model-best.pt; 0 when there is none yet
  double best_value = 0;       ///< its validation value (lower is better)
  /// Sums of the loss terms over the steps since the last log record, the number of steps each term was
  /// computed in, and the number of steps, so that a resumed run logs the same averages as an uninterrupted one.
  std::map<std::string, double> interval_sums;
  std::map<std::string, std::int64_t> interval_counts;
  std::int64_t interval_steps = 0;

  nlohmann::json to_json() const;
  static TrainState from_json(const nlohmann::json& json, const std::string& path);
};

/// Writes the checkpoint to `path` atomically (io::write_file_atomically). Throws core::FileError; on
/// failure the file at `path`, if any, is untouched.
void save_checkpoint(const std::string& path, const nn::FlowNet3D& model, const torch::optim::Optimizer& optimizer,
                     const TrainState& state, const nlohmann::json& config);

/// What a checkpoint holds besides the tensors.
struct CheckpointInfo {
  nlohmann::json config;
  nn::FlowNet3DOptions model_options;
  TrainState state;
};

/// Reads the config, model options and state only. Throws core::FileError naming `path` for a missing,
/// truncated, corrupt or foreign file.
CheckpointInfo read_checkpoint_info(const std::string& path);

/// Restores `model` (built with the stored options) and `optimizer` (built over model's parameters) and the
/// default CPU generator's state; returns the rest. Throws core::FileError naming `path`.
CheckpointInfo load_checkpoint(const std::string& path, nn::FlowNet3D& model, torch::optim::Optimizer& optimizer);

}  // namespace sceneflow::train
