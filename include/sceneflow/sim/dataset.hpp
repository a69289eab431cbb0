#pragma once
/// Simulated datasets: presets, in-memory scenes, and writing them to disk in
/// the layouts the readers of real data understand.
///
/// kitti-like:    OUT/manifest.json, OUT/train/000000.npz ..., OUT/test/000000.npz ...
///                (FlowNet3D KITTI layout; hdl64, dt 0.1 s, cropped to the front
///                camera's 90 deg; full clouds including ground; labels "ground",
///                "object_id", "class", "occluded", "moving"; labels2 "ground",
///                "object_id", "class")
/// nuscenes-like: OUT/manifest.json, OUT/<split>/seq_0000/sweeps/000000.pcd.bin ...
///                (nuScenes LIDAR_TOP: x y z intensity ring; hdl32, 20 Hz, 360 deg)
///                and OUT/<split>/seq_0000/ground_truth/000000.npz for the pair
///                (sweep k, sweep k+1) in the KITTI layout, never needed for training.
///                Splits "train", "val" (model selection) and, with test > 0, "test".
///                Each sequence folder also holds poses.txt (io/poses.hpp: world-from-sensor pose per
///                sweep), and every pair file its ego motion and dt (scene_flow_npz.hpp).
/// flying:        OUT/manifest.json, OUT/train/000000.npz ..., OUT/val/000000.npz ...
///                (FlowNet3D FlyingThings3D layout)
/// The manifest (written last) records version, preset, seed, the full
/// configuration, counts and statistics. Scene i of split s depends only on
/// (seed, s, i), so the files are byte-identical for a seed whatever the
/// thread count.

#include <cstdint>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "sceneflow/core/point_cloud.hpp"
#include "sceneflow/core/progress.hpp"
#include "sceneflow/sim/flying.hpp"
#include "sceneflow/sim/sensor_config.hpp"
#include "sceneflow/sim/world_config.hpp"

namespace sceneflow::sim {

enum class DatasetPreset { kKittiLike, kNuscenesLike, kFlying };

/// "kitti-like" | "nuscenes-like" | "flying"; throws core::ConfigError("preset", ...).
DatasetPreset parse_dataset_preset(const std::string& name);
std::string to_string(DatasetPreset preset);

/// Everything that determines a dataset.
struct DatasetSpec {
  DatasetPreset preset = DatasetPreset::kKittiLike;
  std::uint64_t seed = 0;
  std::int64_t train = 100;   ///< scenes (sequences for nuscenes-like) in "train"
  std::int64_t eval = 50;     ///< scenes (sequences) in "test" (kitti-like) or "val"
  std::int64_t test = 0;      ///< nuscenes-like: held-out labeled sequences in "test" (none: no test split)
  std::int64_t sweeps = 20;   ///< nuscenes-like: sweeps per sequence (>= 2)
  double dt = 0.1;            ///< seconds between the two sweeps of a pair
  double crop_fov_deg = 90.0; ///< kitti-like: horizontal field of view kept (360: none)
  WorldConfig world;
  SensorConfig sensor;
  FlyingConfig flying;

  /// The preset's defaults: kitti-like 100/50 scenes, hdl64, dt 0.1, 90 deg;
  /// nuscenes-like 140/30/30 train/val/test sequences of 20 sweeps, hdl32, dt 0.05, 360 deg;
  /// flying 2000/200 pairs.
  static DatasetSpec defaults(DatasetPreset preset);
  /// Overrides from a JSON object with optional keys "seed", "train", "test"
  /// or "val", "sweeps", "dt", "crop_fov_deg", and sections "world",
  /// "sensor", "flying". Unknown keys throw core::ConfigError.
  void apply_json(const nlohmann::json& json);
  nlohmann::json to_json() const;
  /// Throws core::ConfigError for negative counts, dt <= 0, fewer than 2
  /// sweeps, a bad crop, or any bad world/sensor/flying value.
  void validate() const;

  /// "test" for kitti-like, "val" otherwise.
  std::string eval_split() const;
  /// {"train", eval_split()}, plus "test" for nuscenes-like with test > 0.
  std::vector<std::string> splits() const;
  /// Number of scenes (sequences) in `split`; throws core::ConfigError for an unknown split.
  std::int64_t split_size(const std::string& split) const;
};

/// Seed of scene `index` of `split`: a function of (spec.seed, split, index) only.
std::uint64_t scene_seed(const DatasetSpec& spec, const std::string& split, std::int64_t index);

/// One labeled pair in memory, exactly as write_dataset would store it:
/// kitti-like the cropped pair; flying the FlyingThings-style pair;
/// nuscenes-like the first pair (sweeps 0 and 1) of sequence `index`.
core::FramePair make_scene(const DatasetSpec& spec, const std::string& split, std::int64_t index);

/// A nuscenes-like sequence in memory: `spec.sweeps` sweeps (fields
/// "intensity", "ring") and the sweeps-1 labeled pairs (k, k+1).
struct SimulatedSequence {
  std::vector<core::PointCloud> sweeps;
  std::vector<Eigen::Matrix4d> poses;  ///< world-from-sensor pose of each sweep
  std::vector<core::FramePair> pairs;
};
SimulatedSequence make_sequence(const DatasetSpec& spec, const std::string& split, std::int64_t index);

/// Writes the whole dataset under `out_dir` (created if needed), scenes in
/// parallel on LibTorch's intra-op threads; `progress` is called (never
/// concurrently) with finished scenes/sequences. Returns the manifest.
/// Validates the spec before any work; throws core::FileError on I/O failure.
nlohmann::json write_dataset(const DatasetSpec& spec, const std::string& out_dir,
                             const core::ProgressCallback& progress = {});

}  // namespace sceneflow::sim
