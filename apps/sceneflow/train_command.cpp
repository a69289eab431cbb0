// `sceneflow train`: supervised or self-supervised training of FlowNet3D from a JSON config, with --set
// overrides, --init (start from a pre-trained model), --resume, periodic validation and checkpoints, on one
// process or data-parallel over several (--nproc, or the torch.distributed environment on several machines).

#include <fmt/core.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "commands.hpp"
#include "sceneflow/core/error.hpp"
#include "sceneflow/core/json_config.hpp"
#include "sceneflow/nn/allocator.hpp"
#include "sceneflow/train/checkpoint.hpp"
#include "sceneflow/train/distributed.hpp"
#include "sceneflow/train/trainer.hpp"

namespace sceneflow::cli {

namespace {

struct TrainArgs {
  std::string config;
  std::string out;
  std::vector<std::string> overrides;
  std::string init;
  bool resume = false;
  std::int64_t stop_at = 0;
  int nproc = 1;
  std::string rendezvous;
  std::string bn_stats = "global";
  std::string backend = "gloo";
  double timeout_s = 600;
};

// This program's arguments as it was started (argv[1..]), for the ranks that --nproc starts.
std::vector<std::string> own_arguments() {
  std::ifstream in("/proc/self/cmdline", std::ios::binary);
  const std::string all((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::vector<std::string> args;
  std::size_t start = 0;
  while (start < all.size()) {
    const std::size_t end = all.find('\0', start);
    args.push_back(all.substr(start, end == std::string::npos ? std::string::npos : end - start));
    if (end == std::string::npos) break;
    start = end + 1;
  }
  if (args.empty()) throw core::Error("cannot read this program's command line from /proc/self/cmdline");
  args.erase(args.begin());
  return args;
}

std::string checkpoint_hint(const std::string& out) {
  const std::string checkpoint = (std::filesystem::path(out) / "checkpoint.pt").string();
  std::error_code ec;
  return std::filesystem::exists(checkpoint, ec)
             ? fmt::format("; the last checkpoint {} is intact: continue with --resume", checkpoint)
             : "; no checkpoint was written yet";
}

std::string number(const nlohmann::json& record, const char* key, const char* format = "{:.5f}") {
  const auto it = record.find(key);
  return it == record.end() || !it->is_number() ? std::string("-")
                                                : fmt::format(fmt::runtime(format), it->get<double>());
}

void print_record(const nlohmann::json& r) {
  const std::string type = r.value("type", "");
  if (type == "train") {
    std::string terms;
    for (const char* key : {"supervised", "nn", "cycle"}) {
      if (r.contains(key)) terms += fmt::format("  {} {}", key, number(r, key));
    }
    const std::string allreduce = r.contains("allreduce_mb")
                                      ? fmt::format("  all-reduce {} MB {} s", number(r, "allreduce_mb", "{:.2f}"),
                                                    number(r, "allreduce_wait_s", "{:.3f}"))
                                      : std::string();
    fmt::print(stderr, "step {}/{}  loss {}{}  lr {:.2e}  {} s/step  {} samples/s  data wait {} s{}  ETA {}\n",
               r.value("step", 0), r.value("steps", 0), number(r, "loss"), terms, r.value("lr", 0.0),
               number(r, "s_per_step", "{:.2f}"), number(r, "samples_per_s", "{:.1f}"),
               number(r, "data_wait_s", "{:.3f}"), allreduce, r.value("eta", std::string("-")));
  } else if (type == "val") {
    std::string metrics;
    if (r.contains("epe")) {
      metrics = fmt::format("EPE3D {} m  ACC(0.05) {:.1f}%  ACC(0.1) {:.1f}%  Outliers {:.1f}%  ",
                            number(r, "epe", "{:.4f}"), 100 * r.value("acc_strict", 0.0),
                            100 * r.value("acc_relaxed", 0.0), 100 * r.value("outliers", 0.0));
      if (r.contains("epe_soft")) {
        metrics = fmt::format("{}(gate {}; soft gate {} m)  ", metrics, r.value("gate_threshold", 0.0),
                              number(r, "epe_soft", "{:.4f}"));
      }
    }
    fmt::print(stderr, "validation @ step {} ({} pairs): {}loss {}  nn {}  cycle {}{}\n", r.value("step", 0),
               r.value("pairs", 0), metrics, number(r, "loss"), number(r, "nn"), number(r, "cycle"),
               r.value("best", false) ? "  [best]" : "");
  } else if (type == "start") {
    const int processes = r.value("processes", 1);
    fmt::print(stderr, "{} at step {} of {}: {} training pairs, {} validation pairs, best by {}, {} threads{}\n",
               r.value("resumed", false) ? "resuming" : "training", r.value("step", 0), r.value("steps", 0),
               r.value("train_pairs", 0), r.value("val_pairs", 0), r.value("best_metric", std::string("-")),
               r.value("threads", 0),
               processes > 1 ? fmt::format(" per process, {} processes (batch norm: {})", processes,
                                           r.value("bn_stats", std::string("-")))
                             : std::string());
  }
}

void run_train(const TrainArgs& a, const GlobalOptions& global) {
  nlohmann::json config;
  if (!a.config.empty()) {
    config = core::load_json_file(a.config);
  } else if (a.resume) {
    config = train::read_checkpoint_info((std::filesystem::path(a.out) / "checkpoint.pt").string()).config;
  } else {
    throw CLI::ValidationError("config", "a config file is required (or --resume to continue a run)");
  }
  core::apply_overrides(config, a.overrides);
  const auto timeout = std::chrono::milliseconds(static_cast<std::int64_t>(a.timeout_s * 1000));
  // --nproc N: this process becomes the launcher of N ranks (this program again, with RANK etc. set).
  if (a.nproc > 1 && std::getenv("SCENEFLOW_LAUNCHER_STORE") == nullptr) {
    if (std::getenv("WORLD_SIZE") != nullptr) {
      throw CLI::ValidationError("--nproc", "starts its own processes; drop it when WORLD_SIZE/RANK are set");
    }
    train::check_batch_splits(train::train_config_from_json(config), a.nproc);
    try {
      train::run_local_ranks(a.nproc, "/proc/self/exe", own_arguments(), timeout);
    } catch (const core::Error& e) {
      throw core::Error(fmt::format("data-parallel training with {} processes stopped: {}{}", a.nproc, e.what(),
                                    checkpoint_hint(a.out)));
    }
    return;
  }
  train::DistributedOptions distributed = train::distributed_options_from_environment(a.rendezvous);
  if (a.nproc > 1 && distributed.world_size != a.nproc) {
    throw CLI::ValidationError("--nproc",
                               fmt::format("says {} processes but WORLD_SIZE is {}", a.nproc, distributed.world_size));
  }
  distributed.timeout = timeout;
  distributed.backend = a.backend;
  std::shared_ptr<train::Communicator> communicator;
  if (distributed.world_size > 1) communicator = train::Communicator::connect(distributed);
  const bool root = distributed.rank == 0;
  nn::configure_allocator();

  train::TrainRunOptions options;
  options.out_dir = a.out;
  options.init_model = a.init;
  options.resume = a.resume;
  options.stop_at_step = a.stop_at;
  options.device = checked_device(global);
  options.communicator = communicator;
  options.sync_batch_norm = a.bn_stats == "global";
  if (!global.quiet && root) options.on_record = print_record;
  if (root && communicator && !options.sync_batch_norm) {
    fmt::print(stderr,
               "note: --bn-stats local: each of the {} processes normalises with its own shard's batch-norm "
               "statistics, so the result differs from one process with the same global batch\n",
               distributed.world_size);
  }
  const train::TrainSummary s = train::run_training(config, options);
  if (!root) return;

  const std::string dir = a.out;
  if (s.last_step < s.first_step) {
    fmt::print("nothing to do: the run in {} is already at step {}\n", dir, s.last_step);
    return;
  }
  fmt::print("steps {}..{} of {} in {:.2f} s/step (waited {:.1f} s for data){}\n", s.first_step, s.last_step,
             s.config["schedule"]["steps"].get<std::int64_t>(), s.seconds_per_step, s.data_wait_seconds,
             s.finished ? "" : "; stopped early, continue with --resume");
  if (s.best_step > 0) {
    fmt::print("best validation at step {} ({:.6g}): {}/model-best.pt\n", s.best_step, s.best_value, dir);
  }
  fmt::print("last model: {}/model-last.pt, checkpoint: {}/checkpoint.pt\n", dir, dir);
}

}  // namespace

void add_train_command(CLI::App& app, const GlobalOptions& global) {
  auto* cmd = app.add_subcommand("train", "Train FlowNet3D (supervised or self-supervised) from a JSON config");
  auto a = std::make_shared<TrainArgs>();
  cmd->add_option("config", a->config, "Config file (configs/train/*.json); optional with --resume")
      ->check(CLI::ExistingFile);
  cmd->add_option("--out,-o", a->out, "Run folder: config.json, log.jsonl, checkpoint.pt, model-last.pt, model-best.pt")
      ->required();
  cmd->add_option("--set", a->overrides, "Override a config value, e.g. --set optim.lr=3e-4 (repeatable)");
  cmd->add_option("--init", a->init, "Start from this pre-trained model file (e.g. a previous stage's model-best.pt)")
      ->check(CLI::ExistingFile);
  cmd->add_flag("--resume", a->resume, "Continue the run in --out from its checkpoint, exactly where it stopped");
  cmd->add_option("--stop-at", a->stop_at, "Stop after this step (with a checkpoint), e.g. to split a long run")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--nproc", a->nproc,
                  "Data-parallel training with this many processes on this machine (each gets a shard of every "
                  "global batch; use --threads to set each one's threads)")
      ->check(CLI::Range(1, 1024));
  cmd->add_option("--rendezvous", a->rendezvous,
                  "HOST:PORT of rank 0 for training across machines (instead of MASTER_ADDR/MASTER_PORT; every "
                  "process also needs WORLD_SIZE and RANK)");
  cmd->add_option("--bn-stats", a->bn_stats,
                  "Batch-norm statistics across processes: global (synchronised, the global batch's; default) or "
                  "local (each process's own shard: changes the result)")
      ->check(CLI::IsMember({"global", "local"}));
  cmd->add_option("--backend", a->backend, "Collective backend: gloo (CPU; default) or nccl (CUDA builds)")
      ->check(CLI::IsMember({"gloo", "nccl"}));
  cmd->add_option("--dist-timeout", a->timeout_s,
                  "Seconds a process waits for the others (rendezvous, every collective) before the run stops "
                  "(default 600)")
      ->check(CLI::PositiveNumber);
  cmd->callback([a, &global] { run_train(*a, global); });
}

}  // namespace sceneflow::cli
