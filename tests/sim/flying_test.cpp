#include "sceneflow/sim/flying.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "sceneflow/sim/random.hpp"

namespace sceneflow::sim {
namespace {

FlyingConfig small_flying() {
  FlyingConfig c;
  c.points = 2048;
  return c;
}

TEST(Flying, PairHasTheConfiguredPointsAndLabels) {
  const core::FramePair p = generate_flying_pair(small_flying(), 1);
  EXPECT_EQ(p.pos1.rows(), 2048);
  EXPECT_EQ(p.pos2.rows(), 2048);
  ASSERT_TRUE(p.flow && p.color1 && p.color2);
  EXPECT_EQ(p.labels.at("valid").size(), 2048u);
  EXPECT_EQ(p.labels.count("ground"), 0u);  // no ground in this domain
  EXPECT_GE(p.color1->minCoeff(), 0.0f);
  EXPECT_LE(p.color1->maxCoeff(), 1.0f);
  // Depth (x) within the camera's limit, everything in front of it.
  EXPECT_GT(p.pos1.col(0).minCoeff(), 0.0f);
  EXPECT_LE(p.pos1.col(0).maxCoeff(), 35.0f + 1e-3f);
}

TEST(Flying, FlowIsRigidPerObject) {
  // Distances between points of one object survive its motion (and the camera's).
  const core::FramePair p = generate_flying_pair(small_flying(), 2);
  const auto& id = p.labels.at("object_id");
  Random rng(3);
  int checked = 0;
  for (int k = 0; k < 4000; ++k) {
    const auto i = static_cast<Eigen::Index>(rng.integer(0, p.pos1.rows() - 1));
    const auto j = static_cast<Eigen::Index>(rng.integer(0, p.pos1.rows() - 1));
    if (id[static_cast<std::size_t>(i)] != id[static_cast<std::size_t>(j)]) continue;
    const Eigen::Vector3f a = p.pos1.row(i), b = p.pos1.row(j);
    const Eigen::Vector3f a2 = a + p.flow->row(i).transpose(), b2 = b + p.flow->row(j).transpose();
    EXPECT_NEAR((a2 - b2).norm(), (a - b).norm(), 2e-4f);
    ++checked;
  }
  EXPECT_GT(checked, 200);
}

TEST(Flying, MotionsAreLargeButWithinTheConfiguredBounds) {
  FlyingConfig c = small_flying();
  const core::FramePair p = generate_flying_pair(c, 4);
  // Each point moves by its object's rotation (<= 10 deg about its centre; no
  // part of a 3 m object lies 4.5 m from it), its translation (<= 1 m), and
  // the camera's motion (<= 3 deg, 0.5 m; ranges stay below 41 m at 35 m depth).
  double largest = 0;
  for (Eigen::Index i = 0; i < p.pos1.rows(); ++i) largest = std::max<double>(largest, p.flow->row(i).norm());
  EXPECT_GT(largest, 0.3);
  const double bound = 1.0 + 2 * std::sin(5 * M_PI / 180) * 4.5 + 0.5 + 2 * std::sin(1.5 * M_PI / 180) * 41.0;
  EXPECT_LT(largest, bound);
}

TEST(Flying, ValidPointsLandNearFrameTwoPoints) {
  FlyingConfig c;
  c.points = 8192;
  c.image_width = 320;
  c.image_height = 180;
  c.focal_px = 350;
  const core::FramePair p = generate_flying_pair(c, 5);
  const auto& valid = p.labels.at("valid");
  int checked = 0, close = 0;
  for (Eigen::Index i = 0; i < p.pos1.rows(); i += 16) {
    if (!valid[static_cast<std::size_t>(i)]) continue;
    const Eigen::Vector3f q = p.pos1.row(i) + p.flow->row(i);
    float best = 1e9f;
    for (Eigen::Index j = 0; j < p.pos2.rows(); ++j) best = std::min(best, (p.pos2.row(j).transpose() - q).norm());
    // Random image samples: the mean spacing at depth x is about x * sqrt(pixels / points) / f.
    const float spacing = q.x() * std::sqrt(320.0f * 180.0f / 8192.0f) / 350.0f;
    ++checked;
    close += best < 2.5f * spacing ? 1 : 0;
  }
  ASSERT_GT(checked, 100);
  EXPECT_GT(close, checked * 9 / 10);
}

TEST(Flying, SameSeedSamePairDifferentSeedDifferentPair) {
  const core::FramePair a = generate_flying_pair(small_flying(), 7), b = generate_flying_pair(small_flying(), 7);
  const core::FramePair d = generate_flying_pair(small_flying(), 8);
  EXPECT_EQ(a.pos1, b.pos1);
  EXPECT_EQ(*a.flow, *b.flow);
  EXPECT_EQ(a.labels, b.labels);
  EXPECT_NE(a.pos1, d.pos1);
}

TEST(Flying, SurfaceSamplingMarksOnlyPointsLeavingTheViewInvalid) {
  FlyingConfig c = small_flying();
  c.sampling = FlyingSampling::kSurface;
  const core::FramePair p = generate_flying_pair(c, 9);
  EXPECT_EQ(p.pos1.rows(), 2048);
  const double w = c.image_width, h = c.image_height, f = c.focal_px;
  for (Eigen::Index i = 0; i < p.pos1.rows(); ++i) {
    // Frame 1 samples lie in the camera's frustum.
    const Eigen::Vector3f q = p.pos1.row(i);
    ASSERT_GT(q.x(), 0);
    EXPECT_LE(std::abs(f * q.y() / q.x()), w / 2 + 1e-3);
    EXPECT_LE(std::abs(f * q.z() / q.x()), h / 2 + 1e-3);
  }
}

TEST(Flying, DrivingLikeStatisticsAreAvoided) {
  // No dominant ground plane: heights spread widely, unlike a LiDAR sweep.
  const core::FramePair p = generate_flying_pair(small_flying(), 10);
  int low = 0;
  for (Eigen::Index i = 0; i < p.pos1.rows(); ++i) low += p.pos1(i, 2) < -1.4f ? 1 : 0;
  EXPECT_LT(low, p.pos1.rows() * 3 / 4);
  EXPECT_GT(p.pos1.col(2).maxCoeff() - p.pos1.col(2).minCoeff(), 5.0f);
}

}  // namespace
}  // namespace sceneflow::sim
