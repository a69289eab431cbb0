#include "sceneflow/eval/moving_points.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

#include "sceneflow/core/error.hpp"

namespace sceneflow::eval {
namespace {

// A static scene seen from a sensor that moves (yaw + translation), with points 0..9 on an object that moves
// by a further 0.5 m.
core::FramePair ego_scene() {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<float> u(-10.f, 10.f);
  core::FramePair pair;
  pair.pos1.resize(200, 3);
  for (int i = 0; i < 200; ++i) pair.pos1.row(i) << u(rng), u(rng), 0.1f * u(rng);
  const Eigen::Matrix3f r = Eigen::AngleAxisf(0.04f, Eigen::Vector3f::UnitZ()).toRotationMatrix();
  core::Points moved = (pair.pos1 * r.transpose()).rowwise() + Eigen::RowVector3f(-1.f, 0.2f, 0.f);
  for (int i = 0; i < 10; ++i) moved.row(i) += Eigen::RowVector3f(0.5f, 0.f, 0.f);
  pair.flow = moved - pair.pos1;
  pair.pos2 = moved;
  return pair;
}

TEST(MovingPoints, UsesTheMovingLabelsWhenPresent) {
  core::FramePair pair = ego_scene();
  pair.labels["moving"].assign(200, 0);
  pair.labels["moving"][150] = 1;
  const MovingMask m = moving_points(pair);
  EXPECT_EQ(m.source, MotionSource::kLabels);
  EXPECT_EQ(m.moving[150], 1);
  EXPECT_EQ(m.moving[0], 0);  // the labels win over the flow
}

TEST(MovingPoints, WithoutLabelsFindsFlowThatTheEgoMotionDoesNotExplain) {
  const MovingMask m = moving_points(ego_scene(), 0.05f);
  EXPECT_EQ(m.source, MotionSource::kEgoResidual);
  for (int i = 0; i < 200; ++i) EXPECT_EQ(m.moving[static_cast<std::size_t>(i)], i < 10 ? 1 : 0) << i;
}

TEST(MovingPoints, NoFlowAndNoLabelsGivesNoSplit) {
  core::FramePair pair = ego_scene();
  pair.flow.reset();
  const MovingMask m = moving_points(pair);
  EXPECT_EQ(m.source, MotionSource::kNone);
  EXPECT_TRUE(m.moving.empty());
}

TEST(StaticPositions, RollingShutterPointsTakeTheSensorsMotionFromTheirOwnTime) {
  // The sensor moves 1 m along x per pair (dt 0.1 s, one sweep): a static point moves by T = -1 m in x. A point
  // fired half a sweep early was seen from 0.5 m further back, so it has 1.5 m to go; one fired half a sweep
  // late has 0.5 m.
  core::FramePair pair;
  pair.pos1.resize(3, 3);
  pair.pos1 << 5, 1, 0, 5, 2, 0, 5, 3, 0;
  pair.dt = 0.1;
  registration::RigidMotion ego;
  ego.translation = Eigen::Vector3f(-1, 0, 0);
  EXPECT_TRUE(static_positions(pair, ego).isApprox(ego.apply(pair.pos1)));  // no point times: T·p
  pair.labels["time_us"] = {-50000, 0, 50000};
  const core::Points got = static_positions(pair, ego);
  EXPECT_NEAR(got(0, 0), 5 - 1.5, 1e-5);
  EXPECT_NEAR(got(1, 0), 5 - 1.0, 1e-5);
  EXPECT_NEAR(got(2, 0), 5 - 0.5, 1e-5);
  EXPECT_NEAR(got(2, 1), 3, 1e-5);
  pair.dt.reset();
  EXPECT_THROW(static_positions(pair, ego), core::Error);
}

}  // namespace
}  // namespace sceneflow::eval
