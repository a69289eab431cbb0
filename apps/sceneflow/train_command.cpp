// `sceneflow train`: supervised or self-supervised training of FlowNet3D from a JSON config, with --set
// overrides, --init (start from a pre-trained model), --resume, periodic validation and checkpoints.

#include <fmt/core.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "commands.hpp"
#include "sceneflow/core/error.hpp"
#include "sceneflow/core/json_config.hpp"
#include "sceneflow/nn/allocator.hpp"
#include "sceneflow/train/checkpoint.hpp"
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
};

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
    fmt::print(stderr, "step {}/{}  loss {}{}  lr {:.2e}  {} s/step  {} samples/s  data wait {} s  ETA {}\n",
               r.value("step", 0), r.value("steps", 0), number(r, "loss"), terms, r.value("lr", 0.0),
               number(r, "s_per_step", "{:.2f}"), number(r, "samples_per_s", "{:.1f}"),
               number(r, "data_wait_s", "{:.3f}"), r.value("eta", std::string("-")));
  } else if (type == "val") {
    std::string metrics;
    if (r.contains("epe")) {
      metrics = fmt::format("EPE3D {} m  ACC(0.05) {:.1f}%  ACC(0.1) {:.1f}%  Outliers {:.1f}%  ",
                            number(r, "epe", "{:.4f}"), 100 * r.value("acc_strict", 0.0),
                            100 * r.value("acc_relaxed", 0.0), 100 * r.value("outliers", 0.0));
    }
    fmt::print(stderr, "validation @ step {} ({} pairs): {}loss {}  nn {}  cycle {}{}\n", r.value("step", 0),
               r.value("pairs", 0), metrics, number(r, "loss"), number(r, "nn"), number(r, "cycle"),
               r.value("best", false) ? "  [best]" : "");
  } else if (type == "start") {
    fmt::print(stderr, "{} at step {} of {}: {} training pairs, {} validation pairs, best by {}, {} threads\n",
               r.value("resumed", false) ? "resuming" : "training", r.value("step", 0), r.value("steps", 0),
               r.value("train_pairs", 0), r.value("val_pairs", 0), r.value("best_metric", std::string("-")),
               r.value("threads", 0));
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
  nn::configure_allocator();

  train::TrainRunOptions options;
  options.out_dir = a.out;
  options.init_model = a.init;
  options.resume = a.resume;
  options.stop_at_step = a.stop_at;
  options.device = checked_device(global);
  if (!global.quiet) options.on_record = print_record;
  const train::TrainSummary s = train::run_training(config, options);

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
  cmd->callback([a, &global] { run_train(*a, global); });
}

}  // namespace sceneflow::cli
