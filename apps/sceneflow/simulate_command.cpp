// `sceneflow simulate`: write a simulated dataset (kitti-like, nuscenes-like,
// flying) or print summary statistics of one, or of scenes made in memory.

#include <fmt/core.h>

#include <nlohmann/json.hpp>
#include <string>

#include "commands.hpp"
#include "sceneflow/core/error.hpp"
#include "sceneflow/io/atomic_file.hpp"
#include "sceneflow/sim/dataset.hpp"
#include "sceneflow/sim/statistics.hpp"

namespace sceneflow::cli {

namespace {

struct SimulateOptions {
  std::string preset;
  std::string out;
  std::string config;
  std::string from;
  std::uint64_t seed = 0;
  std::int64_t train = -1, test = -1, val = -1, sequences = -1, sweeps = -1;
  bool stats = false;
  bool json = false;
  std::int64_t scenes = 8;
};

// Preset defaults, then the config file, then the flags.
sim::DatasetSpec build_spec(const SimulateOptions& o, CLI::App* cmd) {
  sim::DatasetSpec spec = sim::DatasetSpec::defaults(sim::parse_dataset_preset(o.preset));
  if (!o.config.empty()) {
    const std::vector<std::uint8_t> bytes = io::read_file_bytes(o.config);
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(bytes.begin(), bytes.end());
    } catch (const nlohmann::json::exception& e) {
      throw core::FileError(o.config, std::string("invalid JSON: ") + e.what());
    }
    try {
      spec.apply_json(j);
    } catch (const core::ConfigError& e) {
      throw core::FileError(o.config, e.what());
    }
  }
  const bool nuscenes = spec.preset == sim::DatasetPreset::kNuscenesLike;
  if (cmd->count("--seed")) spec.seed = o.seed;
  if (o.train >= 0) spec.train = o.train;
  if (o.sequences >= 0) {
    if (!nuscenes) throw CLI::ValidationError("--sequences", "only applies to --preset nuscenes-like");
    if (o.train >= 0 && o.train != o.sequences) {
      throw CLI::ValidationError("--sequences", "contradicts --train (they are the same count)");
    }
    spec.train = o.sequences;
  }
  if (o.test >= 0) {
    if (nuscenes) {
      spec.test = o.test;  // held-out labeled sequences beside val
    } else if (spec.eval_split() != "test") {
      throw CLI::ValidationError("--test", o.preset + " has a val split; use --val");
    } else {
      spec.eval = o.test;
    }
  }
  if (o.val >= 0) {
    if (spec.eval_split() != "val") throw CLI::ValidationError("--val", o.preset + " has a test split; use --test");
    spec.eval = o.val;
  }
  if (o.sweeps >= 0) {
    if (!nuscenes) throw CLI::ValidationError("--sweeps", "only applies to --preset nuscenes-like");
    spec.sweeps = o.sweeps;
  }
  spec.validate();
  return spec;
}

std::string percent(double fraction) {
  return fraction < 0 ? std::string("n/a") : fmt::format("{:.1f} %", 100.0 * fraction);
}

void print_statistics(const sim::SummaryStatistics& s, const std::string& preset, const std::string& source,
                      bool as_json) {
  if (as_json) {
    nlohmann::json j = s.to_json();
    j["preset"] = preset;
    j["source"] = source;
    fmt::print("{}\n", j.dump(2));
    return;
  }
  fmt::print("{}: {} pairs ({})\n", preset, s.pairs, source);
  fmt::print("  points per sweep (frame 1)      {:.0f}\n", s.mean_points);
  fmt::print("  non-ground points (ground label) {:.0f}  (min {:.0f}, max {:.0f})\n", s.mean_nonground_points,
             s.min_nonground_points, s.max_nonground_points);
  fmt::print("  points above z = -1.4 m         {:.0f}\n", s.mean_above_threshold_points);
  fmt::print("  |flow| of non-ground points [m] p50 {:.3f}  p90 {:.3f}  p99 {:.3f}  max {:.3f}  mean {:.3f}\n",
             s.flow_p50, s.flow_p90, s.flow_p99, s.flow_max, s.flow_mean);
  fmt::print("  moving (non-ground points)      {}\n", percent(s.moving_fraction));
  fmt::print("  not visible at t+dt             {}\n", percent(s.occluded_fraction));
  if (preset == "kitti-like") {
    fmt::print("  reference: the FlowNet3D KITTI files hold about 16k-20k non-ground points per scene\n");
  } else if (preset == "nuscenes-like") {
    fmt::print("  reference: a nuScenes LIDAR_TOP sweep (HDL-32E, 20 Hz, 360 deg) holds about 34k points\n");
  } else {
    fmt::print("  reference: FlowNet3D's FlyingThings3D pairs hold 8192 points per frame\n");
  }
}

// A count flag: an integer >= 0, with a short message otherwise.
CLI::Validator count_check(bool positive = false) {
  return CLI::Validator(
      [positive](std::string& text) -> std::string {
        try {
          std::size_t used = 0;
          const long long v = std::stoll(text, &used);
          if (used == text.size() && (positive ? v > 0 : v >= 0)) return "";
        } catch (const std::exception&) {
        }
        return std::string("expected an integer ") + (positive ? "> 0" : ">= 0") + ", got '" + text + "'";
      },
      positive ? "N>0" : "N>=0");
}

}  // namespace

void add_simulate_command(CLI::App& app, const GlobalOptions& global) {
  auto* cmd = app.add_subcommand("simulate",
                                 "Write a simulated dataset (procedural driving world + LiDAR, or flying objects) "
                                 "with exact ground-truth scene flow, or print its statistics");
  auto o = std::make_shared<SimulateOptions>();
  cmd->add_option("--preset", o->preset, "Dataset preset: kitti-like, nuscenes-like or flying")
      ->required()
      ->check(CLI::IsMember({"kitti-like", "nuscenes-like", "flying"}));
  cmd->add_option("--out", o->out, "Output directory (required unless --stats)");
  cmd->add_option("--seed", o->seed, "Dataset seed; scene i of a split depends only on (seed, split, i)")
      ->capture_default_str();
  cmd->add_option("--train", o->train, "Scenes in train (sequences for nuscenes-like)")->check(count_check());
  cmd->add_option("--test", o->test,
                  "Scenes in test (kitti-like; nuscenes-like: held-out labeled sequences beside val, 30 by default)")
      ->check(count_check());
  cmd->add_option("--val", o->val, "Scenes in val (nuscenes-like: sequences; flying: pairs)")
      ->check(count_check());
  cmd->add_option("--sequences", o->sequences, "nuscenes-like: train sequences (same as --train)")
      ->check(count_check());
  cmd->add_option("--sweeps", o->sweeps, "nuscenes-like: sweeps per sequence (>= 2)")->check(count_check());
  cmd->add_option("--config", o->config, "JSON file overriding the preset (keys as in configs/sim/*.json)")
      ->check(CLI::ExistingFile);
  cmd->add_flag("--stats", o->stats,
                "Print summary statistics: of the dataset just written (with --out), of one on disk "
                "(--from DIR), or of --scenes scenes made in memory");
  cmd->add_option("--from", o->from, "With --stats: an existing dataset directory")->check(CLI::ExistingDirectory);
  cmd->add_option("--scenes", o->scenes, "With --stats and no dataset: scenes to simulate in memory")
      ->check(count_check(true))
      ->capture_default_str();
  cmd->add_flag("--json", o->json, "With --stats: print the statistics as JSON");
  cmd->callback([o, cmd, &global] {
    if (!o->from.empty() && !o->stats) throw CLI::ValidationError("--from", "only used with --stats");
    if (!o->from.empty() && !o->out.empty()) throw CLI::ValidationError("--from", "give either --out or --from");
    if (o->out.empty() && !o->stats) throw CLI::ValidationError("--out", "required (the dataset directory)");
    if (cmd->count("--json") && !o->stats) throw CLI::ValidationError("--json", "only used with --stats");
    const sim::DatasetSpec spec = build_spec(*o, cmd);  // every check before any work

    if (!o->from.empty()) {
      ProgressDisplay display("reading " + o->from, global);
      const sim::SummaryStatistics s = sim::dataset_statistics(o->from, display.callback());
      display.finish();
      print_statistics(s, o->preset, o->from, o->json);
      return;
    }
    if (o->out.empty()) {
      sim::SummaryStatistics s;
      {
        ProgressDisplay display("simulating " + o->preset, global);
        s = sim::simulated_statistics(spec, o->scenes, display.callback());
      }
      print_statistics(s, o->preset, fmt::format("{} scenes in memory, seed {}", o->scenes, spec.seed), o->json);
      return;
    }
    {
      ProgressDisplay display("simulating " + o->preset, global);
      sim::write_dataset(spec, o->out, display.callback());
    }
    if (o->stats) {
      ProgressDisplay display("reading " + o->out, global);
      const sim::SummaryStatistics s = sim::dataset_statistics(o->out, display.callback());
      display.finish();
      print_statistics(s, o->preset, o->out, o->json);
    }
  });
}

}  // namespace sceneflow::cli
