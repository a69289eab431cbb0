#pragma once
/// `sceneflow train` as a library call: checks everything, then trains with periodic validation, logging
/// and atomic checkpoints, and stops safely on a non-finite loss.
///
/// RUN_DIR layout: config.json (the effective config), log.jsonl (one JSON record per logged step,
/// validation, start, end and error), checkpoint.pt (everything to resume), model-last.pt (the weights of
/// the last checkpoint), model-best.pt (the best on validation; only with validation).

#include <ATen/core/Tensor.h>

#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>

#include "sceneflow/train/train_config.hpp"

namespace sceneflow::train {

struct TrainRunOptions {
  std::string out_dir;     ///< RUN_DIR (created if needed)
  std::string init_model;  ///< model file to start from (stage initialisation); empty: fresh weights
  /// Continue RUN_DIR/checkpoint.pt. The stored config is used; a config passed along may differ from it
  /// only in schedule.steps, log_every, val_every, checkpoint_every and data.workers / cache_size.
  bool resume = false;
  /// Stop after this step (with a checkpoint) although schedule.steps is further; 0: never.
  std::int64_t stop_at_step = 0;
  std::string device = "cpu";
  /// Called on the training thread with every record as it is appended to log.jsonl.
  std::function<void(const nlohmann::json& record)> on_record;
  /// Test hook: may replace a step's loss before the non-finite guard inspects it.
  std::function<void(std::int64_t step, at::Tensor& loss)> loss_hook;
};

struct TrainSummary {
  std::int64_t first_step = 0;  ///< first step run by this call
  std::int64_t last_step = 0;   ///< last step completed (and checkpointed)
  bool finished = false;        ///< reached schedule.steps
  std::int64_t best_step = 0;   ///< 0 without validation
  double best_value = 0;
  double seconds_per_step = 0;   ///< wall time per step in this call
  double data_wait_seconds = 0;  ///< total time the step loop waited for batches
  nlohmann::json config;         ///< the effective config
};

/// Runs (or resumes) a training run. `config` is the JSON config (null with resume: the stored one). Every
/// check happens before the first step: config values (core::ConfigError naming the key), missing or empty
/// data folders, unlabeled data for an objective that needs labels, an --init model built with other
/// options (core::FileError naming the path). A non-finite loss, gradient or weight stops the run with a
/// core::Error naming the step and the last good checkpoint, which is never overwritten by a bad state.
TrainSummary run_training(const nlohmann::json& config, const TrainRunOptions& options);

}  // namespace sceneflow::train
