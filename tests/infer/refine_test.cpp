#include "sceneflow/infer/refine.hpp"

#include <gtest/gtest.h>

#include <random>

#include "sceneflow/core/error.hpp"
#include "support/rigid_motions.hpp"

namespace sceneflow::infer {
namespace {

// Two dense blobs 6 m apart, sampled afresh in frame 2 (nothing moves): each is one cluster.
core::Points two_blobs(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(-0.6f, 0.6f);
  core::Points p(800, 3);
  for (Eigen::Index i = 0; i < p.rows(); ++i) p.row(i) << u(rng) + (i < 400 ? 0.f : 6.f), u(rng), u(rng);
  return p;
}

TEST(RefinePrediction, OnlyTheNetworksOwnFlowDecidesWhichClustersStayStill) {
  core::FramePair pair;
  pair.pos1 = two_blobs(1);
  pair.pos2 = two_blobs(2);
  FlowPrediction p;
  p.flow = core::Points::Zero(800, 3);
  p.flow.col(0).setConstant(0.01f);  // 1 cm off the (identity) ego motion everywhere
  p.predicted.assign(800, 1);
  p.ground.assign(800, 0);
  p.ego_motion = registration::RigidMotion{};
  RefineOptions options;
  options.method = Refinement::kClusters;
  options.clusters.min_estimated_motion = 0.05;
  data::GroundRemovalOptions ground;
  ground.method = data::GroundRemoval::kNone;

  // A flow made without a network (a baseline) informs no point: both clusters are searched.
  FlowPrediction baseline = p;
  registration::ClusterRefinementStats stats = refine_prediction(pair, baseline, ground, options);
  EXPECT_EQ(stats.clusters, 2);
  EXPECT_EQ(stats.still_by_estimate, 0);

  // The network's own flow on the first blob only: that cluster keeps the ego motion unsearched.
  FlowPrediction network = p;
  network.from_network.assign(800, 0);
  std::fill(network.from_network.begin(), network.from_network.begin() + 400, 1);
  stats = refine_prediction(pair, network, ground, options);
  EXPECT_EQ(stats.clusters, 2);
  EXPECT_EQ(stats.still_by_estimate, 1);
  EXPECT_LT(network.flow.topRows(400).cwiseAbs().maxCoeff(), 1e-6f);
}

// A still wall and floor and a post that moves, seen from a sensor that moves by `ego`; the flow estimate is the
// truth plus 5 cm along the wall (where a network is least sure) and the post's own motion.
struct StreetPair {
  core::FramePair pair;
  FlowPrediction estimate;
  std::vector<std::uint8_t> post;
};

StreetPair street_pair(const registration::RigidMotion& ego) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<float> u(-5.f, 5.f), h(0.f, 2.f), small(-0.3f, 0.3f);
  StreetPair s;
  const Eigen::Index n = 3000;
  s.pair.pos1.resize(n, 3);
  s.post.assign(static_cast<std::size_t>(n), 0);
  for (Eigen::Index i = 0; i < n; ++i) {
    switch (i % 4) {
      case 0:
        s.pair.pos1.row(i) << u(rng), 5.f, h(rng);
        break;
      case 1:
        s.pair.pos1.row(i) << -5.f, u(rng), h(rng);
        break;
      case 2:
        s.pair.pos1.row(i) << u(rng), u(rng), -1.f;
        break;
      default:
        s.pair.pos1.row(i) << 1.f + small(rng), -1.f + small(rng), h(rng);
        s.post[static_cast<std::size_t>(i)] = 1;
    }
  }
  s.pair.pos2 = ego.apply(s.pair.pos1);
  s.estimate.flow = s.pair.pos2 - s.pair.pos1;
  for (Eigen::Index i = 0; i < n; ++i) {
    if (s.post[static_cast<std::size_t>(i)]) s.estimate.flow.row(i) += Eigen::RowVector3f(0.8f, 0.4f, 0.f);
    if (s.pair.pos1(i, 1) == 5.f) s.estimate.flow(i, 0) -= 0.05f;
  }
  s.estimate.predicted.assign(static_cast<std::size_t>(n), 1);
  s.estimate.ground.assign(static_cast<std::size_t>(n), 0);
  return s;
}

TEST(RefinePrediction, TheRigidStepGivesStillPointsTheMotionReadOffTheFlow) {
  const registration::RigidMotion ego = test::yaw_motion(0.01f, {0.7f, 0.05f, 0.f});
  StreetPair s = street_pair(ego);
  const core::Points estimated = s.estimate.flow;
  RefineOptions options;
  options.method = Refinement::kRigid;
  data::GroundRemovalOptions ground;
  ground.method = data::GroundRemoval::kNone;
  FlowPrediction p = s.estimate;
  p.ground[0] = 1;  // a ground point: whatever flow the ground rule gave it, it gets the motion
  p.flow.row(0).setZero();
  EXPECT_EQ(refine_prediction(s.pair, p, ground, options).clusters, 0);
  ASSERT_TRUE(p.ego_motion.has_value());  // no stage gave one: the motion read off the flow is it now
  const core::Points truth = registration::ego_flow(s.pair.pos1, ego);
  EXPECT_LT((p.flow.row(0) - truth.row(0)).norm(), 0.02f);
  for (Eigen::Index i = 1; i < p.flow.rows(); ++i) {
    if (s.post[static_cast<std::size_t>(i)]) {
      ASSERT_EQ((p.flow.row(i) - estimated.row(i)).norm(), 0.f) << i;  // it moves otherwise: left as estimated
    } else {
      ASSERT_LT((p.flow.row(i) - truth.row(i)).norm(), 0.02f) << i;  // the slide along the wall is gone
    }
  }

  // With an ego motion from a stage, that motion is the one given, and it stays.
  FlowPrediction staged = s.estimate;
  staged.ego_motion = ego;
  refine_prediction(s.pair, staged, ground, options);
  EXPECT_EQ((staged.ego_motion->translation - ego.translation).norm(), 0.f);
  for (Eigen::Index i = 0; i < p.flow.rows(); ++i) {
    if (!s.post[static_cast<std::size_t>(i)]) {
      ASSERT_LT((staged.flow.row(i) - truth.row(i)).norm(), 1e-5f) << i;
    }
  }

  // A size mismatch is an error, not a silent skip.
  FlowPrediction bad = s.estimate;
  bad.from_network.assign(5, 1);
  EXPECT_THROW(refine_prediction(s.pair, bad, ground, options), core::Error);
}

}  // namespace
}  // namespace sceneflow::infer
