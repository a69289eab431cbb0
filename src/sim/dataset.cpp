#include "sceneflow/sim/dataset.hpp"

#include <ATen/Parallel.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <fmt/core.h>
#include <mutex>
#include <nlohmann/json.hpp>

#include "json_fields.hpp"
#include "sceneflow/core/error.hpp"
#include "sceneflow/core/version.hpp"
#include "sceneflow/io/atomic_file.hpp"
#include "sceneflow/io/flyingthings_npz.hpp"
#include "sceneflow/io/poses.hpp"
#include "sceneflow/io/raw_sweeps.hpp"
#include "sceneflow/io/scene_flow_npz.hpp"
#include "sceneflow/sim/ground_truth.hpp"
#include "sceneflow/sim/random.hpp"
#include "sceneflow/sim/statistics.hpp"
#include "sceneflow/sim/world.hpp"

namespace sceneflow::sim {

namespace fs = std::filesystem;
using nlohmann::json;

DatasetPreset parse_dataset_preset(const std::string& name) {
  if (name == "kitti-like") return DatasetPreset::kKittiLike;
  if (name == "nuscenes-like") return DatasetPreset::kNuscenesLike;
  if (name == "flying") return DatasetPreset::kFlying;
  throw core::ConfigError("preset", "unknown dataset preset '" + name + "' (expected kitti-like, nuscenes-like or flying)");
}

std::string to_string(DatasetPreset preset) {
  switch (preset) {
    case DatasetPreset::kKittiLike: return "kitti-like";
    case DatasetPreset::kNuscenesLike: return "nuscenes-like";
    case DatasetPreset::kFlying: return "flying";
  }
  return "unknown";
}

DatasetSpec DatasetSpec::defaults(DatasetPreset preset) {
  DatasetSpec s;
  s.preset = preset;
  switch (preset) {
    case DatasetPreset::kKittiLike:  // the paper's KITTI split: 100 train / 50 test scenes
      s.train = 100;
      s.eval = 50;
      s.dt = 0.1;
      s.crop_fov_deg = 90.0;
      s.sensor = lidar_preset("hdl64");
      break;
    case DatasetPreset::kNuscenesLike:  // the paper's 700/150 nuScenes scenes, scaled down
      s.train = 140;
      s.eval = 30;
      s.sweeps = 20;
      s.dt = 0.05;
      s.test = 30;
      s.crop_fov_deg = 360.0;
      s.sensor = lidar_preset("hdl32");
      break;
    case DatasetPreset::kFlying:
      s.train = 2000;
      s.eval = 200;
      s.sensor = lidar_preset("hdl64");  // unused
      break;
  }
  return s;
}

std::string DatasetSpec::eval_split() const { return preset == DatasetPreset::kKittiLike ? "test" : "val"; }

std::vector<std::string> DatasetSpec::splits() const {
  if (preset == DatasetPreset::kNuscenesLike && test > 0) return {"train", "val", "test"};
  return {"train", eval_split()};
}

std::int64_t DatasetSpec::split_size(const std::string& split) const {
  if (split == "train") return train;
  if (split == eval_split()) return eval;
  if (split == "test" && preset == DatasetPreset::kNuscenesLike) return test;
  throw core::ConfigError("split", "unknown split '" + split + "' for " + to_string(preset) + " (expected train or " +
                                       eval_split() + ")");
}

void DatasetSpec::apply_json(const json& j) {
  detail::JsonFields f(j, "");
  std::string name = to_string(preset);
  f.read("preset", name);
  if (name != to_string(preset)) {
    throw core::ConfigError("preset", "the config is for '" + name + "' but the preset is '" + to_string(preset) + "'");
  }
  if (f.has("seed")) {
    const json& s = j.at("seed");
    if (!s.is_number_integer() || (s.is_number_integer() && !s.is_number_unsigned() && s.get<std::int64_t>() < 0)) {
      throw core::ConfigError("seed", "expected a non-negative integer, got " + s.dump());
    }
    seed = s.get<std::uint64_t>();
  }
  f.mark("seed");
  f.read("train", train);
  f.read(eval_split().c_str(), eval);
  const std::string other = eval_split() == "test" ? "val" : "test";
  if (preset == DatasetPreset::kNuscenesLike) {
    f.read("test", test);
  } else if (f.has(other.c_str())) {
    throw core::ConfigError(other, to_string(preset) + " has a '" + eval_split() + "' split, not '" + other + "'");
  }
  const bool driving = preset != DatasetPreset::kFlying;
  auto only = [&](const char* key, bool allowed, const std::string& who) {
    if (f.has(key) && !allowed) throw core::ConfigError(key, "only applies to " + who);
  };
  only("sweeps", preset == DatasetPreset::kNuscenesLike, "nuscenes-like");
  only("dt", driving, "kitti-like and nuscenes-like");
  only("crop_fov_deg", driving, "kitti-like and nuscenes-like");
  only("world", driving, "kitti-like and nuscenes-like");
  only("sensor", driving, "kitti-like and nuscenes-like");
  only("flying", !driving, "flying");
  f.read("sweeps", sweeps);
  f.read("dt", dt);
  f.read("crop_fov_deg", crop_fov_deg);
  if (const json* w = f.object("world")) world.apply_json(*w, "world.");
  if (const json* s = f.object("sensor")) sensor.apply_json(*s, "sensor.");
  if (const json* fl = f.object("flying")) flying.apply_json(*fl, "flying.");
  f.finish();
  validate();
}

json DatasetSpec::to_json() const {
  json j;
  j["preset"] = to_string(preset);
  j["seed"] = seed;
  j["train"] = train;
  j[eval_split()] = eval;
  if (preset == DatasetPreset::kFlying) {
    j["flying"] = flying.to_json();
    return j;
  }
  if (preset == DatasetPreset::kNuscenesLike) {
    j["test"] = test;
    j["sweeps"] = sweeps;
  }
  j["dt"] = dt;
  j["crop_fov_deg"] = crop_fov_deg;
  j["world"] = world.to_json();
  j["sensor"] = sensor.to_json();
  return j;
}

void DatasetSpec::validate() const {
  if (train < 0) throw core::ConfigError("train", fmt::format("count must be >= 0, got {}", train));
  if (eval < 0) throw core::ConfigError(eval_split(), fmt::format("count must be >= 0, got {}", eval));
  if (test < 0) throw core::ConfigError("test", fmt::format("count must be >= 0, got {}", test));
  if (train > 10000000 || eval > 10000000) throw core::ConfigError("train", "at most 10000000 scenes per split");
  if (preset == DatasetPreset::kFlying) {
    flying.validate();
    return;
  }
  if (!(dt > 0.0) || !std::isfinite(dt) || dt > 10.0) {
    throw core::ConfigError("dt", fmt::format("must be in (0, 10] seconds, got {}", dt));
  }
  if (preset == DatasetPreset::kNuscenesLike && (sweeps < 2 || sweeps > 100000)) {
    throw core::ConfigError("sweeps", fmt::format("need 2 to 100000 sweeps per sequence, got {}", sweeps));
  }
  if (!(crop_fov_deg > 0.0 && crop_fov_deg <= 360.0)) {
    throw core::ConfigError("crop_fov_deg", fmt::format("must be in (0, 360], got {}", crop_fov_deg));
  }
  world.validate();
  sensor.validate();
  // A scene is a finite stretch of street: the ego must stay well inside it.
  const double duration = preset == DatasetPreset::kNuscenesLike ? dt * static_cast<double>(sweeps - 1) : dt;
  const double travel = world.ego_speed_mps.hi * duration;
  if (travel > world.extent_ahead_m / 2) {
    throw core::ConfigError(preset == DatasetPreset::kNuscenesLike ? "sweeps" : "dt",
                            fmt::format("the ego vehicle would drive {:.0f} m, more than half of world.extent_ahead_m "
                                        "({:.0f} m); shorten the scene or enlarge the world",
                                        travel, world.extent_ahead_m));
  }
}

std::uint64_t scene_seed(const DatasetSpec& spec, const std::string& split, std::int64_t index) {
  const std::uint64_t base = combine_seed(combine_seed(spec.seed, hash_name(to_string(spec.preset))), hash_name(split));
  return combine_seed(base, static_cast<std::uint64_t>(index));
}

namespace {

World scene_world(const DatasetSpec& spec, std::uint64_t seed, double duration) {
  WorldConfig w = spec.world;
  w.duration_s = std::max(w.duration_s, duration);
  return generate_world(w, combine_seed(seed, 1));
}

constexpr double kPi = 3.14159265358979323846;

core::FramePair kitti_scene(const DatasetSpec& spec, std::uint64_t seed) {
  const World world = scene_world(spec, seed, spec.dt);
  const double limit = spec.crop_fov_deg >= 360.0 ? 180.0 : spec.crop_fov_deg / 2;
  const RayCaster snap1 = world.snapshot(0.0);
  const RayCaster snap2 = world.snapshot(spec.dt);
  const Sweep s1 = cast_sweep(world, snap1, spec.sensor, world.sensor_pose(0.0, spec.sensor.mount_height_m), 0.0,
                              combine_seed(seed, 2), limit);
  const Sweep s2 = cast_sweep(world, snap2, spec.sensor, world.sensor_pose(spec.dt, spec.sensor.mount_height_m),
                              spec.dt, combine_seed(seed, 3), limit);
  core::FramePair pair = make_frame_pair(world, spec.sensor, s1, s2, snap2);
  if (limit < 180.0) {
    // A point that leaves the camera's view is not seen again either.
    std::vector<std::int32_t>& occluded = pair.labels["occluded"];
    for (Eigen::Index i = 0; i < pair.pos1.rows(); ++i) {
      const Eigen::Vector3f q = pair.pos1.row(i) + pair.flow->row(i);
      if (std::abs(std::atan2(q.y(), q.x())) > limit * kPi / 180.0) occluded[static_cast<std::size_t>(i)] = 1;
    }
  }
  return pair;
}

}  // namespace

namespace {

// The first `count` sweeps of sequence `index` (the world always spans the
// whole sequence, so a prefix equals the start of the full sequence).
SimulatedSequence sequence_prefix(const DatasetSpec& spec, const std::string& split, std::int64_t index,
                                  std::int64_t count) {
  const std::uint64_t seed = scene_seed(spec, split, index);
  const World world = scene_world(spec, seed, spec.dt * static_cast<double>(spec.sweeps - 1));
  SimulatedSequence seq;
  Sweep previous;
  for (std::int64_t k = 0; k < count; ++k) {
    const double t = spec.dt * static_cast<double>(k);
    const RayCaster snapshot = world.snapshot(t);
    Sweep sweep = cast_sweep(world, snapshot, spec.sensor, world.sensor_pose(t, spec.sensor.mount_height_m), t,
                             combine_seed(seed, 100 + static_cast<std::uint64_t>(k)));
    seq.sweeps.push_back(sweep.cloud());
    seq.poses.push_back(sweep.world_from_sensor.matrix());
    if (k > 0) seq.pairs.push_back(make_frame_pair(world, spec.sensor, previous, sweep, snapshot));
    previous = std::move(sweep);
  }
  return seq;
}

void check_index(const DatasetSpec& spec, const std::string& split, std::int64_t index) {
  const std::int64_t n = spec.split_size(split);
  if (index < 0 || index >= n) {
    throw core::ConfigError("index", fmt::format("scene {} outside the {} split of {}", index, split, n));
  }
}

}  // namespace

SimulatedSequence make_sequence(const DatasetSpec& spec, const std::string& split, std::int64_t index) {
  if (spec.preset != DatasetPreset::kNuscenesLike) {
    throw core::ConfigError("preset", "sequences exist only for nuscenes-like, not " + to_string(spec.preset));
  }
  spec.validate();
  check_index(spec, split, index);
  return sequence_prefix(spec, split, index, spec.sweeps);
}

core::FramePair make_scene(const DatasetSpec& spec, const std::string& split, std::int64_t index) {
  spec.validate();
  check_index(spec, split, index);
  const std::uint64_t seed = scene_seed(spec, split, index);
  switch (spec.preset) {
    case DatasetPreset::kKittiLike:
      return kitti_scene(spec, seed);
    case DatasetPreset::kFlying:
      return generate_flying_pair(spec.flying, seed);
    case DatasetPreset::kNuscenesLike: {
      SimulatedSequence seq = sequence_prefix(spec, split, index, 2);
      return std::move(seq.pairs.front());
    }
  }
  throw core::ConfigError("preset", "unknown preset");
}

namespace {

void make_directory(const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw core::FileError(dir.string(), "cannot create directory: " + ec.message());
  if (!fs::is_directory(dir)) throw core::FileError(dir.string(), "not a directory");
}

std::string file_name(std::int64_t i, const char* extension) { return fmt::format("{:06d}{}", i, extension); }
std::string sequence_name(std::int64_t i) { return fmt::format("seq_{:04d}", i); }

struct WorkItem {
  std::string split;
  std::int64_t index;
};

}  // namespace

json write_dataset(const DatasetSpec& spec, const std::string& out_dir, const core::ProgressCallback& progress) {
  spec.validate();
  const fs::path root(out_dir);
  if (out_dir.empty()) throw core::FileError(out_dir, "output directory name is empty");
  make_directory(root);

  std::vector<WorkItem> items;
  for (const std::string& split : spec.splits()) {
    make_directory(root / split);
    for (std::int64_t i = 0; i < spec.split_size(split); ++i) items.push_back({split, i});
  }
  const bool sequences = spec.preset == DatasetPreset::kNuscenesLike;
  const auto total = static_cast<std::int64_t>(items.size());

  std::mutex mutex;  // guards progress, done, stats, first error
  std::int64_t done = 0;
  std::int64_t points = 0, sweeps_written = 0, pairs_written = 0;
  StatisticsAccumulator stats;
  std::atomic<bool> failed{false};
  if (progress) progress(0, total);

  at::parallel_for(0, total, 1, [&](std::int64_t begin, std::int64_t end) {
    StatisticsAccumulator local;
    std::int64_t local_points = 0, local_sweeps = 0, local_pairs = 0;
    for (std::int64_t k = begin; k < end && !failed.load(); ++k) {
      const WorkItem& item = items[static_cast<std::size_t>(k)];
      try {
        if (sequences) {
          const fs::path dir = root / item.split / sequence_name(item.index);
          make_directory(dir / "sweeps");
          make_directory(dir / "ground_truth");
          const SimulatedSequence seq = make_sequence(spec, item.split, item.index);
          for (std::size_t s = 0; s < seq.sweeps.size(); ++s) {
            io::write_nuscenes_bin((dir / "sweeps" / file_name(static_cast<std::int64_t>(s), ".pcd.bin")).string(),
                                   seq.sweeps[s]);
            local_points += seq.sweeps[s].size();
            ++local_sweeps;
          }
          io::write_poses((dir / "poses.txt").string(), seq.poses);
          for (std::size_t p = 0; p < seq.pairs.size(); ++p) {
            io::write_kitti_sceneflow((dir / "ground_truth" / file_name(static_cast<std::int64_t>(p), ".npz")).string(),
                                      seq.pairs[p]);
            local.add(seq.pairs[p]);
            ++local_pairs;
          }
        } else {
          const core::FramePair pair = make_scene(spec, item.split, item.index);
          const std::string path = (root / item.split / file_name(item.index, ".npz")).string();
          if (spec.preset == DatasetPreset::kFlying) {
            io::write_flyingthings(path, pair);
          } else {
            io::write_kitti_sceneflow(path, pair);
          }
          local.add(pair);
          local_points += pair.pos1.rows() + pair.pos2.rows();
          local_sweeps += 2;
          ++local_pairs;
        }
      } catch (...) {
        failed = true;
        throw;
      }
      std::lock_guard<std::mutex> lock(mutex);
      ++done;
      if (progress) progress(done, total);
    }
    std::lock_guard<std::mutex> lock(mutex);
    stats.merge(local);
    points += local_points;
    sweeps_written += local_sweeps;
    pairs_written += local_pairs;
  });

  json manifest;
  manifest["format"] = "sceneflow-simulated-dataset";
  manifest["format_version"] = 1;
  manifest["sceneflow_version"] = core::version();
  manifest["preset"] = to_string(spec.preset);
  manifest["seed"] = spec.seed;
  manifest["config"] = spec.to_json();
  manifest["coordinates"] = "metres; sensor frame at each sweep's time; x forward, y left, z up";
  if (spec.preset == DatasetPreset::kFlying) {
    manifest["layout"] = "flyingthings3d-npz";
  } else {
    manifest["layout"] = sequences ? "nuscenes-pcd-bin sweeps + kitti-sceneflow-npz ground truth" : "kitti-sceneflow-npz";
    manifest["scan_order"] = to_string(spec.sensor.scan_order);
    manifest["sweep_model"] = spec.sensor.rolling_shutter
                                  ? "rolling shutter (each column at its own time, points in its sensor frame)"
                                  : "instantaneous (no rolling shutter)";
  }
  json splits = json::object();
  for (const std::string& split : spec.splits()) {
    json entry;
    json labeled = json::array();
    const std::int64_t n = spec.split_size(split);
    if (sequences) {
      entry["sequences"] = n;
      entry["sweeps_per_sequence"] = spec.sweeps;
      json dirs = json::array();
      for (std::int64_t i = 0; i < n; ++i) {
        dirs.push_back(split + "/" + sequence_name(i));
        for (std::int64_t p = 0; p + 1 < spec.sweeps; ++p) {
          labeled.push_back(split + "/" + sequence_name(i) + "/ground_truth/" + file_name(p, ".npz"));
        }
      }
      entry["sequence_dirs"] = dirs;
    } else {
      entry["scenes"] = n;
      for (std::int64_t i = 0; i < n; ++i) labeled.push_back(split + "/" + file_name(i, ".npz"));
    }
    entry["labeled_files"] = labeled;
    splits[split] = entry;
  }
  manifest["splits"] = splits;
  manifest["counts"] = {{"work_items", total}, {"pairs", pairs_written}, {"sweeps", sweeps_written}, {"points", points}};
  manifest["statistics"] = stats.summary().to_json();
  const std::string text = manifest.dump(2) + "\n";
  io::write_file_atomically((root / "manifest.json").string(), std::vector<std::uint8_t>(text.begin(), text.end()));
  return manifest;
}

}  // namespace sceneflow::sim
