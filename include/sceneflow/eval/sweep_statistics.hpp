#pragma once
/// What a LiDAR sweep looks like, to set simulated sweeps beside real ones: how many points, how far, how many on
/// the ground, at which elevations, and how densely spaced. No labels are needed, so the same numbers come from
/// a real log, a simulated split or any folder of sweeps (`sceneflow info --stats`).

#include <array>
#include <cstdint>
#include <vector>

#include "sceneflow/core/point_cloud.hpp"

namespace sceneflow::eval {

struct SweepStatistics {
  std::int64_t sweeps = 0;
  double points = 0;  ///< per sweep
  /// Horizontal range bands of the statistics: [0, 10), [10, 20), [20, 35), [35, 50) and >= 50 m.
  static constexpr std::array<double, 4> kRangeEdges = {10.0, 20.0, 35.0, 50.0};
  std::array<double, 5> range_share{};  ///< share of the points in each band
  double ground_share = 0;              ///< share of the points on the RANSAC ground plane (data::non_ground)
  /// Elevation seen from the sensor, atan2(z, horizontal range): the share above 0°, from 0 to -10°, below -10°.
  std::array<double, 3> elevation_share{};
  /// Median distance (m) from a non-ground point to its nearest neighbour in the same sweep, in the first three
  /// range bands (0 where a band is empty): the sampling density that clustering and nearest-neighbour losses see.
  std::array<double, 3> spacing_median{};
};

/// Adds sweeps one by one ([N,3], sensor frame, z up); the spacing is measured on every `spacing_stride`-th
/// point. An empty sweep counts as a sweep of no points.
class SweepStatisticsAccumulator {
 public:
  explicit SweepStatisticsAccumulator(std::int64_t spacing_stride = 4);
  void add(const core::Points& sweep);
  SweepStatistics result() const;

 private:
  std::int64_t stride_;
  std::int64_t sweeps_ = 0, points_ = 0, ground_ = 0;
  std::array<std::int64_t, 5> range_{};
  std::array<std::int64_t, 3> elevation_{};
  std::array<std::vector<float>, 3> spacing_;
};

}  // namespace sceneflow::eval
