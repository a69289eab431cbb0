#include "sceneflow/eval/moving_points.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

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

}  // namespace
}  // namespace sceneflow::eval
