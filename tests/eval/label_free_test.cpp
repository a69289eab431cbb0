#include "sceneflow/eval/label_free.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "sceneflow/core/error.hpp"

namespace sceneflow::eval {
namespace {

// Points spread over ranges 2..60 m in a plane; frame 2 is frame 1 moved by `shift`.
core::Points ring_points(int n, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> range(2.f, 60.f), angle(0.f, 6.2831853f), height(-1.f, 2.f);
  core::Points p(n, 3);
  for (int i = 0; i < n; ++i) {
    const float r = range(rng), a = angle(rng);
    p.row(i) << r * std::cos(a), r * std::sin(a), height(rng);
  }
  return p;
}

// The brute-force reference: the nearest point of `to` from `q`.
double nearest_distance(const core::Points& to, const Eigen::RowVector3f& q) {
  double best = 1e30;
  for (Eigen::Index j = 0; j < to.rows(); ++j) best = std::min(best, static_cast<double>((to.row(j) - q).norm()));
  return best;
}

TEST(LabelFree, ExactFlowScoresZeroAndZeroFlowScoresTheCappedNearestDistance) {
  const core::Points pos1 = ring_points(400, 1);
  const Eigen::RowVector3f shift(0.6f, -0.2f, 0.f);
  const core::Points pos2 = pos1.rowwise() + shift;
  const registration::PointIndex next(pos2);
  const std::vector<std::uint8_t> all(400, 1);
  const core::Points exact = core::Points::Zero(400, 3).rowwise() + shift;
  EXPECT_NEAR(label_free_sums(pos1, exact, all, next, nullptr, nullptr).next_sweep_total().mean(), 0.0, 1e-6);

  LabelFreeOptions o;
  o.cap = 0.5f;
  const core::Points zero = core::Points::Zero(400, 3);
  double reference = 0;
  for (Eigen::Index i = 0; i < 400; ++i) reference += std::min(0.5, nearest_distance(pos2, pos1.row(i)));
  const LabelFreeSums s = label_free_sums(pos1, zero, all, next, nullptr, nullptr, o);
  EXPECT_EQ(s.next_sweep_total().count, 400);
  EXPECT_NEAR(s.next_sweep_total().sum, reference, 1e-3);
  EXPECT_TRUE(s.cycle.empty());
}

TEST(LabelFree, BandsSplitByHorizontalRangeAndOnlyScoredPointsCount) {
  core::Points pos1(5, 3);
  pos1 << 5, 0, 0, 0, 15, 0, -25, 0, 3, 30, 30, 0, 1, 1, 0;
  const core::Points pos2 = pos1.rowwise() + Eigen::RowVector3f(0.f, 0.f, 0.3f);
  const registration::PointIndex next(pos2);
  const LabelFreeSums s = label_free_sums(pos1, core::Points::Zero(5, 3), {1, 1, 1, 1, 0}, next, nullptr, nullptr);
  ASSERT_EQ(s.next_sweep.size(), 4u);
  for (int k = 0; k < 4; ++k) {
    EXPECT_EQ(s.next_sweep[static_cast<std::size_t>(k)].count, 1) << k;
    EXPECT_NEAR(s.next_sweep[static_cast<std::size_t>(k)].mean(), 0.3, 1e-6) << k;
  }
}

TEST(LabelFree, CycleIsZeroForConsistentFlowAndTheMotionForAOneWayOne) {
  const core::Points pos1 = ring_points(300, 2);
  const Eigen::RowVector3f shift(0.4f, 0.f, 0.f);
  const core::Points pos2 = pos1.rowwise() + shift;
  const registration::PointIndex next(pos2);
  const std::vector<std::uint8_t> all(300, 1);
  const core::Points forward = core::Points::Zero(300, 3).rowwise() + shift;
  const core::Points backward = core::Points::Zero(300, 3).rowwise() - shift;
  EXPECT_NEAR(label_free_sums(pos1, forward, all, next, &backward, nullptr).cycle_total().mean(), 0.0, 1e-6);
  const core::Points still = core::Points::Zero(300, 3);
  EXPECT_NEAR(label_free_sums(pos1, forward, all, next, &still, nullptr).cycle_total().mean(), 0.4, 1e-6);
  const core::Points short_backward = core::Points::Zero(10, 3);
  EXPECT_THROW(label_free_sums(pos1, forward, all, next, &short_backward, nullptr), core::Error);
}

TEST(LabelFree, StaticConsistencyScoresTheOdometrysStaticPointsOnly) {
  // A static world seen from a sensor that moved 0.5 m along x, with one object of 20 points moving along y.
  core::Points pos1 = ring_points(220, 5);
  registration::RigidMotion motion;
  motion.translation << -0.5f, 0.f, 0.f;  // frame-1 to frame-2 coordinates
  core::Points pos2 = motion.apply(pos1);
  for (int i = 0; i < 20; ++i) pos2(i, 1) += 3.f;
  const registration::PointIndex next(pos2);
  const std::vector<std::uint8_t> all(220, 1);
  const core::Points ego = motion.apply(pos1) - pos1;
  const LabelFreeSums exact = label_free_sums(pos1, ego, all, next, nullptr, &motion);
  EXPECT_EQ(exact.static_total().count, 200);  // the moving object is not static under the odometry
  EXPECT_NEAR(exact.static_total().mean(), 0.0, 1e-6);
  const LabelFreeSums zero = label_free_sums(pos1, core::Points::Zero(220, 3), all, next, nullptr, &motion);
  EXPECT_NEAR(zero.static_total().mean(), 0.5, 1e-5);
}

TEST(LabelFree, SumsAddOverPairs) {
  LabelFreeSums a, b;
  a.next_sweep = {{2, 0.2}, {1, 0.5}};
  b.next_sweep = {{1, 0.1}, {0, 0.0}};
  a.add(b);
  EXPECT_EQ(a.next_sweep_total().count, 4);
  EXPECT_NEAR(a.next_sweep_total().mean(), 0.2, 1e-12);
  EXPECT_NEAR(a.next_sweep[0].mean(), 0.1, 1e-12);
}

TEST(LabelFree, ReversedPairSwapsTheFramesAndInvertsTheEgoMotion) {
  core::FramePair pair;
  pair.pos1 = ring_points(5, 3);
  pair.pos2 = ring_points(7, 4);
  pair.labels["ground"] = {0, 1, 0, 0, 1};
  pair.labels2["ground"] = {1, 1, 0, 0, 0, 0, 0};
  pair.flow = core::Points::Zero(5, 3);
  Eigen::Matrix4d ego = Eigen::Matrix4d::Identity();
  ego.topLeftCorner<3, 3>() = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  ego.topRightCorner<3, 1>() << 1.0, -2.0, 0.5;
  pair.ego_motion = ego;
  const core::FramePair r = reversed_pair(pair);
  EXPECT_EQ(r.pos1.rows(), 7);
  EXPECT_EQ(r.labels.at("ground"), pair.labels2.at("ground"));
  EXPECT_FALSE(r.flow);
  ASSERT_TRUE(r.ego_motion);
  EXPECT_TRUE((*r.ego_motion * ego).isIdentity(1e-12));
}

}  // namespace
}  // namespace sceneflow::eval
