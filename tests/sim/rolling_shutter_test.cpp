// Rolling-shutter sweeps: each column fires at its own time from the sensor's pose then, into the world as it
// is then; the ground truth takes each point from its own time to sweep 2's time. Checked against the
// closed-form planar motion of test::planar_pose, not against the simulator's own pose code.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include <nlohmann/json.hpp>

#include "sceneflow/core/error.hpp"
#include "sceneflow/sim/ground_truth.hpp"
#include "sceneflow/sim/lidar.hpp"
#include "sceneflow/sim/random.hpp"
#include "sceneflow/sim/sensor_config.hpp"
#include "sim/sim_fixtures.hpp"
#include "support/sim_reference.hpp"

namespace sceneflow::sim {
namespace {

using Eigen::Isometry3d;
using Eigen::Vector3d;

// Ego: start (0, -1), heading 0.05 rad, 12 m/s, turning at 0.2 rad/s.
constexpr test::EgoPath kEgo{0.0, -1.0, 0.05, 12.0, 0.2};

World moving_ego(World w) { return kEgo.on(std::move(w)); }
Isometry3d expected_sensor(double t, double h) { return kEgo.sensor(t, h); }

SensorConfig rolling_sensor() {
  SensorConfig s = test::small_sensor();
  s.rolling_shutter = true;
  s.rate_hz = 10.0;
  return s;
}

// Column c of C fires at t + (c / C - 0.5) / rate: written out here, not read from the simulator.
double firing_time(const Sweep& sweep, std::size_t i, const SensorConfig& s, double t) {
  return t + (static_cast<double>(sweep.column[i]) / s.columns() - 0.5) / s.rate_hz;
}

TEST(RollingShutter, StillSensorInAStaticWorldSeesTheInstantaneousSweep) {
  const World w = test::static_street();  // the ego does not move
  SensorConfig s = rolling_sensor();
  s.range_noise_m = 0.02;
  s.dropout = 0.05;
  const Sweep rolling = cast_sweep(w, s, 0.4, 11);
  s.rolling_shutter = false;
  const Sweep instant = cast_sweep(w, s, 0.4, 11);
  ASSERT_GT(instant.size(), 1000);
  EXPECT_EQ(rolling.points, instant.points);
  EXPECT_EQ(rolling.object_id, instant.object_id);
  EXPECT_EQ(rolling.intensity, instant.intensity);
  EXPECT_TRUE(instant.column_world_from_sensor.empty());
  for (double t : instant.point_time) EXPECT_EQ(t, 0.4);
}

TEST(RollingShutter, EachPointIsInTheSensorFrameOfItsOwnFiringTime) {
  const World w = moving_ego(test::static_street());
  const SensorConfig s = rolling_sensor();
  const double t = 0.3;
  const Sweep sweep = cast_sweep(w, s, t, 2);
  ASSERT_GT(sweep.size(), 1000);
  double worst = 0, skew = 0;
  double earliest = 1e9, latest = -1e9;
  for (std::size_t i = 0; i < static_cast<std::size_t>(sweep.size()); ++i) {
    const double ti = firing_time(sweep, i, s, t);
    EXPECT_NEAR(sweep.point_time[i], ti, 1e-12);
    earliest = std::min(earliest, ti);
    latest = std::max(latest, ti);
    const Vector3d p = sweep.points.row(static_cast<Eigen::Index>(i)).transpose().cast<double>();
    worst = std::max(worst, (expected_sensor(ti, s.mount_height_m) * p - sweep.surface[i]).norm());
    // How far off the point would be, read in the sensor frame of the sweep's time.
    skew = std::max(skew, (expected_sensor(t, s.mount_height_m) * p - sweep.surface[i]).norm());
  }
  EXPECT_LT(worst, 1e-4);
  EXPECT_GT(skew, 0.4);  // 12 m/s over half a sweep is 0.6 m
  EXPECT_NEAR(earliest, t - 0.05, 0.01);
  EXPECT_NEAR(latest, t + 0.05, 0.01);
}

TEST(RollingShutter, StaticFlowTakesEachPointFromItsOwnTimeToSweepTwosTime) {
  const World w = moving_ego(test::static_street());
  SensorConfig s = rolling_sensor();
  s.range_noise_m = 0.03;  // the map applies to the measured point
  const double t1 = 0.2, dt = 0.1;
  const core::FramePair pair = simulate_pair(w, s, t1, dt, 4);
  const Sweep sweep1 = cast_sweep(w, s, t1, combine_seed(4, 0));  // the same rays as the pair's first sweep
  ASSERT_EQ(sweep1.points, pair.pos1);
  const Isometry3d s2 = expected_sensor(t1 + dt, s.mount_height_m);
  const Isometry3d one_map = s2.inverse() * expected_sensor(t1, s.mount_height_m);
  double worst = 0, off_one_map = 0;
  for (Eigen::Index i = 0; i < pair.pos1.rows(); ++i) {
    const Vector3d p = pair.pos1.row(i).transpose().cast<double>();
    const Vector3d got = (pair.pos1.row(i) + pair.flow->row(i)).transpose().cast<double>();
    const double ti = firing_time(sweep1, static_cast<std::size_t>(i), s, t1);
    worst = std::max(worst, (got - s2.inverse() * expected_sensor(ti, s.mount_height_m) * p).norm());
    off_one_map = std::max(off_one_map, (got - one_map * p).norm());
  }
  EXPECT_LT(worst, 1e-4);
  EXPECT_GT(off_one_map, 0.4);  // no single rigid map of the recorded sweep is the flow
}

TEST(RollingShutter, MovingBoxIsHitWhereItIsAtEachColumnsTimeAndMovesFromThere) {
  World w = moving_ego(test::static_street());
  w.objects.resize(2);  // the side walls only
  const Vector3d half(2.0, 0.9, 0.8);
  WorldObject box = test::box_object(9, 12.0, 4.0, 0.4, half, SemanticClass::kCar);
  box.upright = true;  // on flat ground: the pose is the planar one
  box.trajectory.speed = 15.0;
  box.trajectory.yaw_rate = -0.5;
  w.objects.push_back(box);
  const SensorConfig s = rolling_sensor();
  const double t1 = 0.0, t2 = 0.1;
  const core::FramePair pair = simulate_pair(w, s, t1, t2 - t1, 6);
  const Sweep sweep1 = cast_sweep(w, s, t1, combine_seed(6, 0));
  const auto body = [](double t) { return test::planar_pose(12.0, 4.0, 0.4, 15.0, -0.5, t); };
  const Isometry3d s2 = expected_sensor(t2, s.mount_height_m);
  int box_points = 0;
  for (Eigen::Index i = 0; i < pair.pos1.rows(); ++i) {
    const std::size_t k = static_cast<std::size_t>(i);
    if (pair.labels.at("object_id")[k] != 9) continue;
    ++box_points;
    const double ti = firing_time(sweep1, k, s, t1);
    // The hit lies on the box's surface as the box stood at the column's time.
    const Vector3d local = body(ti).inverse() * sweep1.surface[k] - Vector3d(0, 0, half.z());
    EXPECT_LT((local.cwiseAbs() - half).maxCoeff(), 1e-6) << "point " << i;
    const Vector3d p = pair.pos1.row(i).transpose().cast<double>();
    const Vector3d want = s2.inverse() * body(t2) * body(ti).inverse() * expected_sensor(ti, s.mount_height_m) * p;
    const Vector3d got = (pair.pos1.row(i) + pair.flow->row(i)).transpose().cast<double>();
    EXPECT_LT((got - want).norm(), 1e-4) << "point " << i;
    EXPECT_EQ(pair.labels.at("moving")[k], 1);
  }
  EXPECT_GT(box_points, 30);
}

TEST(RollingShutter, IsReadFromAndWrittenToTheSensorJson) {
  SensorConfig s = SensorConfig::from_json(nlohmann::json{{"rolling_shutter", true}});
  EXPECT_TRUE(s.rolling_shutter);
  EXPECT_TRUE(SensorConfig::from_json(s.to_json()).rolling_shutter);
  EXPECT_FALSE(lidar_preset("hdl64").rolling_shutter);
  EXPECT_THROW(SensorConfig::from_json(nlohmann::json{{"rolling_shutter", "yes"}}), core::ConfigError);
}

}  // namespace
}  // namespace sceneflow::sim
