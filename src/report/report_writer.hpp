#pragma once
// The report of `sceneflow reproduce`: tables (Markdown + JSON), figures and
// renders. Private to the report module.

#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "sceneflow/core/point_cloud.hpp"
#include "sceneflow/infer/predict.hpp"
#include "sceneflow/report/reproduce.hpp"

namespace sceneflow::report {

/// A reproduction profile (configs/reproduce/*.json).
struct Profile {
  std::string name;
  std::string description;
  std::vector<std::string> tables;
  std::vector<std::uint64_t> seeds;
  std::vector<std::uint64_t> ablation_seeds;
  std::uint64_t data_seed = 7;
  nlohmann::json data;
  std::int64_t num_points = 2048;
  std::int64_t batch_size = 8;
  nlohmann::json steps;
  std::int64_t val_every = 0;
  std::int64_t render_scenes = 2;
  nlohmann::json pretrain;
  /// "chunks": the authors' consecutive windows (training on index windows); "interpolate": N points sampled
  /// from the whole cloud (training on random subsets), flow interpolated to every point; "patches": local
  /// N-point patches (training on patches).
  std::string protocol = "chunks";
  /// Forward field of view kept of the nuscenes-like 360° sweeps when training on them (360: all).
  double nuscenes_crop_fov_deg = 360.0;
  /// Adam settings of the fine-tuning stages (empty: the paper's, lr 1e-4).
  nlohmann::json optim;
  /// Ego-motion compensation of every training stage and of the evaluation (none: the paper's setting).
  std::string ego_motion = "none";
};

/// Per scored point of a whole test split: end-point error, ground-truth
/// flow magnitude, local density (points/m^3 within 0.1 m).
struct PointRecords {
  std::vector<float> error, magnitude, density;

  void add(const core::FramePair& pair, const infer::FlowPrediction& prediction);
  void save(const std::string& path) const;
  static PointRecords load(const std::string& path);
};

struct ReportInputs {
  Profile profile;
  std::string out_dir;
  std::map<std::string, nlohmann::json> eval;  ///< model key -> evaluation JSON
  std::map<std::string, PointRecords> points;  ///< model key (without seed for baselines) -> records
  std::vector<std::string> runs_for_curves;
  std::vector<std::string> test_files;
  nlohmann::json stages;
  std::string pretrained;
  ReproduceOptions options;
  std::int64_t num_points = 2048;
  double wall_seconds = 0;
};

/// Writes OUT/report.md, OUT/report.json and the PNG figures; returns report.json's content.
nlohmann::json write_report(const ReportInputs& inputs);

}  // namespace sceneflow::report
