#pragma once
/// Background preparation of training batches: worker threads prepare the batches of the next steps while
/// the network computes the current one. Which pairs and random draws a step gets is fixed by
/// training_plan(), so the batches are identical whatever the thread count or timing.

#include <condition_variable>
#include <cstdint>
#include <exception>
#include <map>
#include <mutex>
#include <thread>
#include <vector>

#include "sceneflow/train/batch.hpp"

namespace sceneflow::train {

class BatchLoader {
 public:
  /// Prepares the batches of steps first_step, first_step + 1, ... up to last_step with `workers` threads,
  /// at most `workers + 1` batches ahead of the consumer. A rank of a data-parallel run prepares the slots
  /// [slot_begin, slot_end) of each global batch of `batch_size` (default: all of them).
  BatchLoader(const ExampleSource& source, const ObjectiveConfig& objective, std::int64_t batch_size,
              std::uint64_t seed, std::int64_t first_step, std::int64_t last_step, std::int64_t workers,
              std::int64_t slot_begin = 0, std::int64_t slot_end = -1);
  /// Stops and joins the workers (a batch being prepared is finished first).
  ~BatchLoader();
  BatchLoader(const BatchLoader&) = delete;
  BatchLoader& operator=(const BatchLoader&) = delete;

  /// The batch of the next step, waiting for it if needed; rethrows a worker's error (core::FileError naming
  /// the file) when that step is reached. Throws core::Error past last_step.
  Batch next();
  /// Seconds next() spent waiting for workers so far (a loader bottleneck shows here).
  double wait_seconds() const { return wait_seconds_; }

 private:
  void work();

  const ExampleSource& source_;
  ObjectiveConfig objective_;
  std::int64_t batch_size_;
  std::int64_t slot_begin_;
  std::int64_t slot_end_;
  std::uint64_t seed_;
  std::int64_t last_step_;
  std::int64_t ahead_;
  std::int64_t next_claim_;
  std::int64_t next_take_;
  std::map<std::int64_t, Batch> ready_;
  std::map<std::int64_t, std::exception_ptr> failed_;
  bool stop_ = false;
  std::mutex mutex_;
  std::condition_variable changed_;
  std::vector<std::thread> threads_;
  double wait_seconds_ = 0;
};

}  // namespace sceneflow::train
