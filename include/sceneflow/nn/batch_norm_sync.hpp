#pragma once
/// Synchronised batch norm for data-parallel training. In training mode, batch norm normalises with the
/// statistics of the whole global batch: the per-channel sums of its forward pass (mean, variance) and of its
/// backward pass (Σ g, Σ g·x̂) are summed over every process, as PyTorch's SyncBatchNorm does. The parameter
/// gradients stay per-process sums; the trainer's gradient all-reduce adds them up.
///
/// The synchroniser is chosen per thread (BatchNormSyncScope) and captured by each forward pass, so that its
/// backward pass uses the same one whichever thread runs it.

#include <vector>

namespace sceneflow::nn {

class BatchNormSync {
 public:
  virtual ~BatchNormSync() = default;
  /// Replaces `values` by their element-wise sum over all processes. Every process calls it the same number
  /// of times in the same order with vectors of the same length (a collective).
  virtual void sum(std::vector<double>& values) = 0;
};

/// While alive, training-mode batch norm on this thread sums its statistics through `sync` (nullptr:
/// statistics of this process's batch only). Scopes nest.
class BatchNormSyncScope {
 public:
  explicit BatchNormSyncScope(BatchNormSync* sync);
  ~BatchNormSyncScope();
  BatchNormSyncScope(const BatchNormSyncScope&) = delete;
  BatchNormSyncScope& operator=(const BatchNormSyncScope&) = delete;

 private:
  BatchNormSync* previous_;
};

/// The synchroniser of this thread's innermost scope, or nullptr.
BatchNormSync* current_batch_norm_sync();

}  // namespace sceneflow::nn
