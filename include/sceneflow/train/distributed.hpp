#pragma once
/// Data-parallel training over processes and machines on torch.distributed's c10d (ProcessGroupGloo on CPU,
/// ProcessGroupNCCL when built against a LibTorch with NCCL).
///
/// Each rank trains on a disjoint shard of every global batch (training_plan() fixes the pairs and random draws
/// of each slot whatever the world size), the gradients are summed over the ranks during the backward pass in
/// buckets, and batch norm uses the statistics of the global batch (the Communicator is the trainer's
/// nn::BatchNormSync). Rank 0 alone writes logs, checkpoints and models. Every collective has the run's timeout,
/// and a peer that fails or dies makes the others' next collective throw, so a run stops instead of hanging.
///
/// A launch: `sceneflow train --nproc N` on one machine (run_local_ranks() below hosts the rendezvous store and
/// runs the ranks as child processes), or on several machines the usual environment of torch.distributed on
/// every process: MASTER_ADDR, MASTER_PORT, WORLD_SIZE, RANK (rank 0 hosts the store).

#include <ATen/core/Tensor.h>

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "sceneflow/nn/batch_norm_sync.hpp"

namespace sceneflow::train {

/// Where one process stands in a data-parallel run.
struct DistributedOptions {
  int rank = 0;
  int world_size = 1;
  std::string master_addr = "127.0.0.1";
  int master_port = 29500;
  /// Rank 0 hosts the rendezvous store (torch.distributed's env:// convention); false when a launcher that is
  /// not a rank hosts it (run_local_ranks).
  bool rank0_hosts_store = true;
  /// Limit for the rendezvous and for every collective.
  std::chrono::milliseconds timeout{std::chrono::minutes(10)};
  std::string backend = "gloo";  ///< gloo, or nccl (a CUDA build of LibTorch with NCCL)
};

/// The options of this process from the environment: RANK, WORLD_SIZE, MASTER_ADDR, MASTER_PORT (world size 1
/// when WORLD_SIZE is unset). `rendezvous` ("HOST:PORT", may be empty) replaces MASTER_ADDR/MASTER_PORT.
/// SCENEFLOW_LAUNCHER_STORE=1 (set by run_local_ranks) says the launcher hosts the store. Throws
/// core::ConfigError naming the variable or option for a malformed or inconsistent value.
DistributedOptions distributed_options_from_environment(const std::string& rendezvous);

/// Counters of the collectives a Communicator ran (for the log).
struct CommunicationStats {
  std::int64_t all_reduces = 0;
  std::int64_t bytes = 0;   ///< payload bytes all-reduced
  double wait_seconds = 0;  ///< time spent blocked waiting for collectives to complete
};

/// A process group: the collectives the trainer needs. Failures (a peer gone, a timeout) throw core::Error
/// naming the collective and this rank.
class Communicator : public nn::BatchNormSync {
 public:
  /// Joins the run (blocks until all world_size ranks have joined, up to the timeout).
  static std::shared_ptr<Communicator> connect(const DistributedOptions& options);
  ~Communicator() override;
  Communicator(const Communicator&) = delete;
  Communicator& operator=(const Communicator&) = delete;

  int rank() const { return rank_; }
  int size() const { return size_; }

  /// Element-wise sum over the ranks, in place (blocking). Also the batch-norm synchroniser.
  void sum(std::vector<double>& values) override;
  /// Element-wise sum over the ranks of a contiguous tensor, in place (blocking).
  void sum(at::Tensor& tensor);
  /// Starts summing `tensor` in place; wait() completes it (in the order the sums were started). `what` names the
  /// collective in a failure's message.
  class Pending;
  std::unique_ptr<Pending> start_sum(at::Tensor& tensor, const char* what = "all-reduce");
  /// Replaces `values` on every rank by rank `root`'s values (same length on every rank).
  void broadcast(std::vector<double>& values, int root);

  const CommunicationStats& stats() const { return stats_; }

 private:
  struct Impl;
  Communicator(std::unique_ptr<Impl> impl, int rank, int size);
  void wait(Pending& pending);

  std::unique_ptr<Impl> impl_;
  int rank_;
  int size_;
  CommunicationStats stats_;
};

class Communicator::Pending {
 public:
  ~Pending();
  /// Blocks until the sum is complete (throws as the blocking collectives do).
  void wait();

 private:
  friend class Communicator;
  struct Work;
  Pending(Communicator& owner, std::unique_ptr<Work> work, std::int64_t bytes);
  Communicator& owner_;
  std::unique_ptr<Work> work_;
  std::int64_t bytes_;
  bool done_ = false;
};

/// Sums the gradients of `parameters` over the ranks, overlapped with the backward pass as PyTorch's DDP does:
/// the parameters are grouped into buckets of about `bucket_bytes` in reverse registration order (the order
/// their gradients come in), a hook on each parameter copies its gradient into its bucket, and a full bucket's
/// all-reduce starts while the backward pass goes on. Buckets are started strictly in order, so every rank
/// issues the same collectives in the same order.
class GradientReducer {
 public:
  GradientReducer(std::shared_ptr<Communicator> communicator, std::vector<at::Tensor> parameters,
                  std::int64_t bucket_bytes = 1 << 20);
  ~GradientReducer();
  GradientReducer(const GradientReducer&) = delete;
  GradientReducer& operator=(const GradientReducer&) = delete;

  /// After backward(): starts the buckets not started yet (a parameter without a gradient counts as zero),
  /// waits for all of them and writes the sums into the parameters' .grad.
  void finish();

  std::int64_t bucket_count() const { return static_cast<std::int64_t>(buckets_.size()); }
  std::int64_t bytes_per_step() const { return bytes_per_step_; }

 private:
  struct Bucket {
    at::Tensor flat;                  ///< the gradients of its parameters, concatenated
    std::vector<std::size_t> params;  ///< indices into parameters_
    std::int64_t arrived = 0;
    std::unique_ptr<Communicator::Pending> pending;
  };
  void on_gradient(std::size_t param, const at::Tensor& grad);
  void start_ready_buckets();

  std::shared_ptr<Communicator> communicator_;
  std::vector<at::Tensor> parameters_;
  std::vector<std::size_t> bucket_of_;
  std::vector<std::int64_t> offset_;
  std::vector<bool> arrived_;
  std::vector<unsigned> hooks_;
  std::vector<Bucket> buckets_;
  std::size_t next_bucket_ = 0;
  std::int64_t bytes_per_step_ = 0;
};

/// c10d's TCP store hosted by this process on 127.0.0.1, on a free port the system picks: the rendezvous of ranks
/// on this machine whose rank 0 does not host it (DistributedOptions::rank0_hosts_store false), as for the ranks
/// run_local_ranks() starts. Throws core::Error when it cannot listen.
class LocalRendezvous {
 public:
  explicit LocalRendezvous(std::chrono::milliseconds timeout);
  ~LocalRendezvous();
  LocalRendezvous(const LocalRendezvous&) = delete;
  LocalRendezvous& operator=(const LocalRendezvous&) = delete;
  int port() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// `sceneflow train --nproc N`: hosts the rendezvous store (LocalRendezvous) and runs `program` with
/// `arguments` N times as child processes with RANK, LOCAL_RANK, WORLD_SIZE, MASTER_ADDR, MASTER_PORT and
/// SCENEFLOW_LAUNCHER_STORE=1 in their environment. When a rank fails (non-zero exit, a signal), the others are
/// stopped (SIGTERM, then SIGKILL after `grace`); SIGINT/SIGTERM to the launcher are passed on. Returns 0 when
/// every rank exits 0; otherwise throws core::Error naming the first rank that failed and how.
int run_local_ranks(int nproc, const std::string& program, const std::vector<std::string>& arguments,
                    std::chrono::milliseconds timeout, std::chrono::seconds grace = std::chrono::seconds(10));

}  // namespace sceneflow::train
