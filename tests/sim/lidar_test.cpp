#include "sceneflow/sim/lidar.hpp"

#include <ATen/Parallel.h>
#include <gtest/gtest.h>

#include <cmath>

#include "sim/sim_fixtures.hpp"

namespace sceneflow::sim {
namespace {

constexpr double kDeg = M_PI / 180.0;

TEST(Lidar, BeamMajorScanOrderHasNonDecreasingRingsAndIncreasingColumns) {
  const World w = test::static_street();
  const SensorConfig s = test::small_sensor();
  const Sweep sweep = cast_sweep(w, s, 0.0, 1);
  ASSERT_GT(sweep.size(), 1000);
  for (std::int64_t i = 1; i < sweep.size(); ++i) {
    const auto a = static_cast<std::size_t>(i - 1), b = static_cast<std::size_t>(i);
    ASSERT_LE(sweep.ring[a], sweep.ring[b]);
    if (sweep.ring[a] == sweep.ring[b]) {
      ASSERT_LT(sweep.column[a], sweep.column[b]);
    }
  }
}

TEST(Lidar, AzimuthMajorScanOrderHasNonDecreasingColumns) {
  const World w = test::static_street();
  SensorConfig s = test::small_sensor();
  s.scan_order = ScanOrder::kAzimuthMajor;
  const Sweep sweep = cast_sweep(w, s, 0.0, 1);
  ASSERT_GT(sweep.size(), 1000);
  for (std::int64_t i = 1; i < sweep.size(); ++i) {
    const auto a = static_cast<std::size_t>(i - 1), b = static_cast<std::size_t>(i);
    ASSERT_LE(sweep.column[a], sweep.column[b]);
    if (sweep.column[a] == sweep.column[b]) {
      ASSERT_LT(sweep.ring[a], sweep.ring[b]);
    }
  }
}

TEST(Lidar, FirstColumnLooksBackwardsAndAzimuthTurnsClockwise) {
  EXPECT_NEAR(column_azimuth(0, 1.0), M_PI, 1e-12);
  EXPECT_NEAR(column_azimuth(90, 1.0), M_PI / 2, 1e-12);   // a quarter turn clockwise from behind: left
  EXPECT_NEAR(column_azimuth(180, 1.0), 0.0, 1e-12);       // half a turn: straight ahead
  EXPECT_NEAR(column_azimuth(270, 1.0), -M_PI / 2, 1e-12);
  const Eigen::Vector3d d = beam_direction(0.0, 180, 1.0);
  EXPECT_TRUE(d.isApprox(Eigen::Vector3d(1, 0, 0), 1e-12));
}

TEST(Lidar, FlatGroundReturnsLieAtTheAnalyticRangeOfEachBeam) {
  World w;
  w.ground = test::flat_ground();
  const SensorConfig s = test::small_sensor();
  const Sweep sweep = cast_sweep(w, s, 0.0, 1);
  const std::vector<double> el = s.beam_elevations_deg();
  for (std::int64_t i = 0; i < sweep.size(); ++i) {
    const double e = el[static_cast<std::size_t>(sweep.ring[static_cast<std::size_t>(i)])] * kDeg;
    ASSERT_LT(e, 0.0) << "beams at or above the horizon cannot hit flat ground";
    EXPECT_NEAR(sweep.points.row(i).norm(), s.mount_height_m / std::sin(-e), 1e-3);
    EXPECT_NEAR(sweep.points(i, 2), -s.mount_height_m, 1e-4);
    EXPECT_EQ(sweep.ground[static_cast<std::size_t>(i)], 1);
    EXPECT_EQ(sweep.object_id[static_cast<std::size_t>(i)], 0);
  }
  // Every downward beam whose ground range is within max range returns once per column.
  int expected = 0;
  for (double e : el) {
    if (e < 0 && s.mount_height_m / std::sin(-e * kDeg) <= s.max_range_m &&
        s.mount_height_m / std::tan(-e * kDeg) < 99.0) {
      expected += s.columns();
    }
  }
  EXPECT_EQ(sweep.size(), expected);
}

TEST(Lidar, MaxRangeAndMinRangeAreRespected) {
  World w = test::static_street();
  SensorConfig s = test::small_sensor();
  s.max_range_m = 15.0;
  s.min_range_m = 6.0;
  const Sweep sweep = cast_sweep(w, s, 0.0, 1);
  ASSERT_GT(sweep.size(), 100);
  for (std::int64_t i = 0; i < sweep.size(); ++i) {
    const double r = sweep.points.row(i).norm();
    EXPECT_LE(r, 15.0 + 1e-4);
    EXPECT_GE(r, 6.0 - 1e-4);
  }
}

TEST(Lidar, DropoutRemovesTheConfiguredShareOfReturns) {
  World w;
  w.ground = test::flat_ground();
  SensorConfig s = test::small_sensor();
  const auto full = cast_sweep(w, s, 0.0, 1).size();
  s.dropout = 0.25;
  const auto kept = cast_sweep(w, s, 0.0, 1).size();
  // Binomial(n, 0.75): 5 standard deviations.
  const double n = static_cast<double>(full);
  EXPECT_NEAR(static_cast<double>(kept), 0.75 * n, 5 * std::sqrt(n * 0.25 * 0.75));
}

TEST(Lidar, RangeNoiseHasTheConfiguredStandardDeviation) {
  World w;
  w.ground = test::flat_ground();
  SensorConfig s = test::small_sensor();
  s.range_noise_m = 0.05;
  const Sweep sweep = cast_sweep(w, s, 0.0, 9);
  const std::vector<double> el = s.beam_elevations_deg();
  double sum = 0, sum2 = 0;
  for (std::int64_t i = 0; i < sweep.size(); ++i) {
    const double e = el[static_cast<std::size_t>(sweep.ring[static_cast<std::size_t>(i)])] * kDeg;
    const double err = sweep.points.row(i).norm() - s.mount_height_m / std::sin(-e);
    sum += err;
    sum2 += err * err;
    // The noise-free surface point is kept for ground truth.
    EXPECT_NEAR(sweep.surface[static_cast<std::size_t>(i)].z(), 0.0, 1e-9);
  }
  const double n = static_cast<double>(sweep.size());
  const double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
  EXPECT_NEAR(mean, 0.0, 5 * 0.05 / std::sqrt(n));
  EXPECT_NEAR(sd, 0.05, 0.004);
}

TEST(Lidar, SameSeedSameSweepDifferentSeedDifferentNoise) {
  const World w = test::static_street();
  SensorConfig s = test::small_sensor();
  s.range_noise_m = 0.02;
  s.dropout = 0.05;
  const Sweep a = cast_sweep(w, s, 0.0, 42), b = cast_sweep(w, s, 0.0, 42), c = cast_sweep(w, s, 0.0, 43);
  EXPECT_EQ(a.points, b.points);
  EXPECT_EQ(a.ring, b.ring);
  EXPECT_TRUE(a.points.rows() != c.points.rows() || a.points != c.points);
}

TEST(Lidar, ResultDoesNotDependOnThreadCount) {
  const World w = test::static_street();
  SensorConfig s = test::small_sensor();
  s.range_noise_m = 0.02;
  s.dropout = 0.05;
  const int threads = at::get_num_threads();
  at::set_num_threads(1);
  const Sweep one = cast_sweep(w, s, 0.0, 7);
  at::set_num_threads(2);
  const Sweep two = cast_sweep(w, s, 0.0, 7);
  at::set_num_threads(threads);
  EXPECT_EQ(one.points, two.points);
  EXPECT_EQ(one.object_id, two.object_id);
}

TEST(Lidar, AzimuthLimitKeepsOnlyTheFrontWedgeAndTheSameReturns) {
  const World w = test::static_street();
  SensorConfig s = test::small_sensor();
  s.range_noise_m = 0.02;
  const Sweep full = cast_sweep(w, s, 0.0, 3);
  const Sweep front = cast_sweep(w, s, 0.0, 3, 45.0);
  std::int64_t expected = 0;
  for (std::int64_t i = 0; i < full.size(); ++i) {
    if (std::abs(std::atan2(full.points(i, 1), full.points(i, 0))) <= 45.0 * kDeg + 1e-6) ++expected;
  }
  ASSERT_EQ(front.size(), expected);
  std::int64_t j = 0;
  for (std::int64_t i = 0; i < full.size(); ++i) {
    if (std::abs(std::atan2(full.points(i, 1), full.points(i, 0))) <= 45.0 * kDeg + 1e-6) {
      EXPECT_EQ(full.points.row(i), front.points.row(j++));
    }
  }
}

TEST(Lidar, PresetsMatchTheirDatasheets) {
  const SensorConfig hdl64 = lidar_preset("hdl64");
  EXPECT_EQ(hdl64.beam_count(), 64);
  EXPECT_NEAR(hdl64.beam_elevations_deg().front(), 2.0, 1e-9);
  EXPECT_NEAR(hdl64.beam_elevations_deg().back(), -24.9, 1e-9);
  EXPECT_DOUBLE_EQ(hdl64.rate_hz, 10.0);
  EXPECT_DOUBLE_EQ(hdl64.mount_height_m, 1.73);
  EXPECT_GT(hdl64.rays_per_sweep(), 120000);
  const SensorConfig hdl32 = lidar_preset("hdl32");
  EXPECT_EQ(hdl32.beam_count(), 32);
  EXPECT_NEAR(hdl32.beam_elevations_deg().front(), 10.67, 1e-9);
  EXPECT_NEAR(hdl32.beam_elevations_deg().back(), -30.67, 1e-9);
  EXPECT_DOUBLE_EQ(hdl32.rate_hz, 20.0);
  EXPECT_DOUBLE_EQ(hdl32.mount_height_m, 1.84);
  EXPECT_EQ(hdl32.scan_order, ScanOrder::kAzimuthMajor);
}

TEST(Lidar, SweepCloudCarriesIntensityAndRing) {
  const World w = test::static_street();
  const Sweep sweep = cast_sweep(w, test::small_sensor(), 0.0, 1);
  const core::PointCloud c = sweep.cloud();
  ASSERT_EQ(c.fields.at("ring").size(), static_cast<std::size_t>(sweep.size()));
  ASSERT_EQ(c.fields.at("intensity").size(), static_cast<std::size_t>(sweep.size()));
  for (std::size_t i = 0; i < sweep.ring.size(); ++i) {
    EXPECT_EQ(c.fields.at("ring")[i], static_cast<float>(sweep.ring[i]));
    EXPECT_GE(c.fields.at("intensity")[i], 0.0f);
    EXPECT_LE(c.fields.at("intensity")[i], 255.0f);
  }
}

}  // namespace
}  // namespace sceneflow::sim
