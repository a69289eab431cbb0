#include "sceneflow/sim/world.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "sceneflow/core/error.hpp"
#include "sceneflow/sim/lidar.hpp"
#include "sim/sim_fixtures.hpp"
#include "support/sim_reference.hpp"

namespace sceneflow::sim {
namespace {

WorldConfig small_world() {
  WorldConfig c;
  c.extent_ahead_m = 70;
  c.extent_behind_m = 50;
  c.extent_side_m = 35;
  c.populated_ahead_m = 50;
  c.populated_behind_m = 30;
  return c;
}

int count(const World& w, SemanticClass cls) {
  int n = 0;
  for (const WorldObject& o : w.objects) n += o.semantic == cls ? 1 : 0;
  return n;
}

TEST(World, SameSeedSameWorldDifferentSeedDifferentWorld) {
  const WorldConfig c = small_world();
  const World a = generate_world(c, 5), b = generate_world(c, 5), d = generate_world(c, 6);
  ASSERT_EQ(a.objects.size(), b.objects.size());
  for (std::size_t i = 0; i < a.objects.size(); ++i) {
    EXPECT_EQ(a.objects[i].trajectory.start, b.objects[i].trajectory.start);
    EXPECT_EQ(a.objects[i].shapes.size(), b.objects[i].shapes.size());
  }
  EXPECT_EQ(a.ego.speed, b.ego.speed);
  EXPECT_TRUE(a.objects.size() != d.objects.size() || a.ego.speed != d.ego.speed);
}

TEST(World, CountsAndSpeedsComeFromTheConfig) {
  WorldConfig c = small_world();
  c.moving_cars = {3, 3};
  c.van_fraction = 0.0;
  c.parked_cars = {0, 0};
  c.cyclists = {2, 2};
  c.pedestrians = {4, 4};
  c.stopped_fraction = 0.0;
  c.car_speed_mps = {5, 9};
  c.cyclist_speed_mps = {3, 7};
  c.pedestrian_speed_mps = {1, 2};
  c.ego_speed_mps = {4, 6};
  for (std::uint64_t seed = 0; seed < 5; ++seed) {
    const World w = generate_world(c, seed);
    // Placement may give up on a crowded spot, never add extra agents.
    EXPECT_LE(count(w, SemanticClass::kCar), 3);
    EXPECT_GE(count(w, SemanticClass::kCar), 2);
    EXPECT_EQ(count(w, SemanticClass::kVan), 0);
    EXPECT_LE(count(w, SemanticClass::kCyclist), 2);
    EXPECT_LE(count(w, SemanticClass::kPedestrian), 4);
    EXPECT_GE(w.ego.speed, 4.0);
    EXPECT_LE(w.ego.speed, 6.0);
    for (const WorldObject& o : w.objects) {
      const double v = o.trajectory.speed;
      if (o.semantic == SemanticClass::kCar) {
        EXPECT_TRUE(v >= 5 && v <= 9) << v;
      } else if (o.semantic == SemanticClass::kCyclist) {
        EXPECT_TRUE(v >= 3 && v <= 7) << v;
      } else if (o.semantic == SemanticClass::kPedestrian) {
        EXPECT_TRUE(v >= 1 && v <= 2) << v;
      } else if (o.semantic == SemanticClass::kBuilding || o.semantic == SemanticClass::kPole) {
        EXPECT_FALSE(o.trajectory.moving());
      }
    }
  }
}

TEST(World, StoppedFractionOneStopsEveryAgent) {
  WorldConfig c = small_world();
  c.stopped_fraction = 1.0;
  const World w = generate_world(c, 3);
  for (const WorldObject& o : w.objects) EXPECT_FALSE(o.trajectory.moving());
}

TEST(World, ObjectIdsAreUniqueAndPositive) {
  const World w = generate_world(small_world(), 8);
  std::vector<std::int32_t> ids;
  for (const WorldObject& o : w.objects) ids.push_back(o.id);
  std::sort(ids.begin(), ids.end());
  EXPECT_EQ(std::adjacent_find(ids.begin(), ids.end()), ids.end());
  EXPECT_GT(ids.front(), 0);
}

TEST(World, GroundLiesBelowTheHeightThresholdInTheSensorFrame) {
  const World w = generate_world(small_world(), 2);
  SensorConfig s = test::small_sensor();
  s.mount_height_m = 1.73;
  s.max_range_m = 50;
  const Sweep sweep = cast_sweep(w, s, 0.0, 1);
  int ground = 0, above = 0;
  for (std::int64_t i = 0; i < sweep.size(); ++i) {
    if (!sweep.ground[static_cast<std::size_t>(i)]) continue;
    ++ground;
    above += sweep.points(i, 2) > -1.4f ? 1 : 0;
  }
  ASSERT_GT(ground, 1000);
  EXPECT_LT(above, ground / 100) << above << " of " << ground << " ground points above -1.4 m";
}

TEST(World, SensorStartsOutsideEveryShape) {
  const WorldConfig c = small_world();
  for (std::uint64_t seed = 0; seed < 10; ++seed) {
    const World w = generate_world(c, seed);
    for (double t : {0.0, 0.5, 1.0}) {
      const RayCaster snap = w.snapshot(t);
      const Eigen::Vector3d o = w.sensor_pose(t, 1.73).translation();
      // Inside a closed shape every direction would hit within a few metres.
      int close = 0;
      for (const Eigen::Vector3d& d : {Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(-1, 0, 0), Eigen::Vector3d(0, 1, 0),
                                      Eigen::Vector3d(0, -1, 0), Eigen::Vector3d(0, 0, 1)}) {
        const auto hit = snap.cast(o, d, 1e-6, 1.0);
        close += hit ? 1 : 0;
      }
      EXPECT_LT(close, 5) << "seed " << seed << " t " << t;
    }
  }
}

TEST(World, ConfigRangesAreValidatedBeforeGeneration) {
  WorldConfig c = small_world();
  c.pedestrians = {-1, 3};
  EXPECT_THROW(generate_world(c, 1), core::ConfigError);
}

TEST(Trajectory, ConstantTurnRateMatchesClosedForm) {
  Trajectory t;
  t.start = Eigen::Vector2d(1, 2);
  t.yaw = 0.4;
  t.speed = 6;
  t.yaw_rate = 0.5;
  const Eigen::Isometry3d want = test::planar_pose(1, 2, 0.4, 6, 0.5, 1.3);
  EXPECT_TRUE(t.position_at(1.3).isApprox(want.translation().head<2>(), 1e-12));
  t.yaw_rate = 0;
  EXPECT_TRUE(t.position_at(2).isApprox(Eigen::Vector2d(1 + 12 * std::cos(0.4), 2 + 12 * std::sin(0.4)), 1e-12));
}

}  // namespace
}  // namespace sceneflow::sim
