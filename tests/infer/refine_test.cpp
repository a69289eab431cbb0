#include "sceneflow/infer/refine.hpp"

#include <gtest/gtest.h>

#include <random>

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

}  // namespace
}  // namespace sceneflow::infer
