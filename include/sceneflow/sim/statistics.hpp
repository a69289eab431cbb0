#pragma once
/// Summary statistics of simulated (or real) pairs, to compare a preset with
/// what is known of KITTI and nuScenes.

#include <cstdint>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "sceneflow/core/point_cloud.hpp"
#include "sceneflow/core/progress.hpp"

namespace sceneflow::sim {

/// The height below which the paper's pre-processing calls a point ground
/// (sensor frame, z up).
constexpr float kGroundHeightThreshold = -1.4f;

struct SummaryStatistics {
  std::int64_t pairs = 0;
  double mean_points = 0;                 ///< frame-1 points per sweep
  double mean_nonground_points = 0;       ///< ... without label "ground" (all points if unlabeled)
  double min_nonground_points = 0;
  double max_nonground_points = 0;
  double mean_above_threshold_points = 0; ///< ... with z > kGroundHeightThreshold
  /// |flow| percentiles (metres) over non-ground frame-1 points (1 mm bins).
  double flow_p50 = 0, flow_p90 = 0, flow_p99 = 0, flow_max = 0, flow_mean = 0;
  double moving_fraction = 0;    ///< non-ground points on moving objects (label "moving"); -1 if unlabeled
  double occluded_fraction = 0;  ///< frame-1 points flagged "occluded" or not "valid"; -1 if unlabeled

  nlohmann::json to_json() const;
};

/// Adds pairs one by one. Every sum is kept in integers (flow in micrometres),
/// so neither the order of add() calls nor merging changes the result.
class StatisticsAccumulator {
 public:
  StatisticsAccumulator();
  /// Uses flow (if any), labels "ground", "moving", "occluded" / "valid" when present.
  void add(const core::FramePair& pair);
  /// Adds everything `other` has seen.
  void merge(const StatisticsAccumulator& other);
  SummaryStatistics summary() const;

 private:
  double percentile(double q) const;
  std::int64_t pairs_ = 0;
  std::int64_t points_ = 0, nonground_ = 0, above_ = 0;
  std::int64_t min_nonground_ = 0, max_nonground_ = 0;
  std::int64_t flow_count_ = 0;
  std::int64_t flow_sum_um_ = 0;
  double flow_max_ = 0;
  std::vector<std::int64_t> histogram_;  // 1 mm bins; the last bin holds everything beyond
  std::int64_t moving_ = 0, moving_total_ = 0;
  std::int64_t occluded_ = 0, occluded_total_ = 0;
};

struct DatasetSpec;

/// Statistics of the first `scenes` scenes of the "train" split of `spec`
/// made in memory by make_scene (spec's own train count is ignored), in
/// parallel; `progress` is called never concurrently. Throws
/// core::ConfigError for a bad spec or scenes < 1.
SummaryStatistics simulated_statistics(const DatasetSpec& spec, std::int64_t scenes,
                                       const core::ProgressCallback& progress = {});

/// Statistics of a dataset written by write_dataset (reads its manifest and
/// its labeled files: kitti-like train+test, nuscenes-like ground truth,
/// flying train+val). Throws core::FileError for a missing/invalid manifest.
SummaryStatistics dataset_statistics(const std::string& directory, const core::ProgressCallback& progress = {});

}  // namespace sceneflow::sim
