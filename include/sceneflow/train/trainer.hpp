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
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "sceneflow/train/train_config.hpp"

namespace sceneflow::train {

class Communicator;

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
  /// A rank of a data-parallel run (distributed.hpp): its process group; null in a single process. Every rank
  /// gets the same config and options; rank 0 alone writes RUN_DIR (the other ranks read the checkpoint from it
  /// on resume, so on several machines it must be on a shared filesystem). schedule.batch_size is the global
  /// batch and must be a multiple of the world size.
  std::shared_ptr<Communicator> communicator;
  /// Batch norm with the statistics of the global batch (SyncBatchNorm). false: each rank normalises with its
  /// own shard's statistics, which makes the result differ from a single process with the same global batch.
  bool sync_batch_norm = true;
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

/// Throws core::ConfigError (schedule.batch_size) unless the global batch splits evenly over `processes`.
void check_batch_splits(const TrainConfig& config, int processes);

/// Runs (or resumes) a training run. `config` is the JSON config (null with resume: the stored one). Every
/// check happens before the first step: config values (core::ConfigError naming the key), missing or empty
/// data folders, unlabeled data for an objective that needs labels, an --init model built with other
/// options (core::FileError naming the path). A non-finite loss, gradient or weight stops the run with a
/// core::Error naming the step and the last good checkpoint, which is never overwritten by a bad state.
TrainSummary run_training(const nlohmann::json& config, const TrainRunOptions& options);

}  // namespace sceneflow::train
