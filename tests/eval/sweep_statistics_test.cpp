#include "sceneflow/eval/sweep_statistics.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "sceneflow/core/error.hpp"

namespace sceneflow::eval {
namespace {

// A hand-made sweep in the sensor frame: a flat ground grid 1.73 m below the sensor (0.2 m spacing, x in
// [2, 41.8), y in [-4, 4)), and a wall at x = 15 (0.1 m spacing, y in [-5, 5), z from 0.05 to 2.95 m).
core::Points street() {
  std::vector<Eigen::RowVector3f> rows;
  for (int i = 0; i < 199; ++i) {
    for (int j = 0; j < 40; ++j) rows.emplace_back(2.f + 0.2f * i, -4.f + 0.2f * j, -1.73f);
  }
  for (int j = 0; j < 100; ++j) {
    for (int k = 0; k < 30; ++k) rows.emplace_back(15.f, -5.f + 0.1f * j, 0.05f + 0.1f * k);
  }
  core::Points p(static_cast<Eigen::Index>(rows.size()), 3);
  for (std::size_t i = 0; i < rows.size(); ++i) p.row(static_cast<Eigen::Index>(i)) = rows[i];
  return p;
}

TEST(SweepStatistics, CountsEachShareAndTheSpacingOfAHandMadeSweep) {
  const core::Points sweep = street();
  SweepStatisticsAccumulator acc(1);
  acc.add(sweep);
  acc.add(core::Points(0, 3));  // an empty sweep: a sweep of no points
  const SweepStatistics s = acc.result();
  EXPECT_EQ(s.sweeps, 2);
  EXPECT_DOUBLE_EQ(s.points, sweep.rows() / 2.0);
  // Counted independently: horizontal range bands and elevations of every point.
  std::array<double, 5> range{};
  std::array<double, 3> elevation{};
  for (Eigen::Index i = 0; i < sweep.rows(); ++i) {
    const double r = std::hypot(sweep(i, 0), sweep(i, 1));
    range[r < 10 ? 0 : r < 20 ? 1 : r < 35 ? 2 : r < 50 ? 3 : 4] += 1;
    const double e = std::atan2(sweep(i, 2), r) * 180 / 3.14159265358979323846;
    elevation[e > 0 ? 0 : e >= -10 ? 1 : 2] += 1;
  }
  for (std::size_t b = 0; b < 5; ++b) EXPECT_NEAR(s.range_share[b], range[b] / sweep.rows(), 1e-12) << b;
  for (std::size_t b = 0; b < 3; ++b) EXPECT_NEAR(s.elevation_share[b], elevation[b] / sweep.rows(), 1e-12) << b;
  // The ground grid is the ground (7,960 of 10,960 points); the wall is not.
  EXPECT_NEAR(s.ground_share, 7960.0 / 10960.0, 1e-3);
  // Non-ground points: the wall only, at 15 m, 0.1 m apart; no wall point nearer than 10 m or beyond 20 m.
  EXPECT_NEAR(s.spacing_median[1], 0.1, 1e-5);
  EXPECT_EQ(s.spacing_median[0], 0.0);
  EXPECT_EQ(s.spacing_median[2], 0.0);
  EXPECT_THROW(SweepStatisticsAccumulator(0), core::Error);
}

}  // namespace
}  // namespace sceneflow::eval
