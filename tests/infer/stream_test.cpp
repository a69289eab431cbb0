#include "sceneflow/infer/stream.hpp"

#include <gtest/gtest.h>

#include "sceneflow/core/error.hpp"
#include "sceneflow/io/poses.hpp"
#include "sceneflow/sim/dataset.hpp"

namespace sceneflow::infer {
namespace {

StreamOptions label_free() {
  StreamOptions o;
  o.ground.method = data::GroundRemoval::kRansac;
  o.refine.method = Refinement::kClusters;
  o.refine.clusters.max_registered_points = 1000;
  return o;
}

sim::SimulatedSequence four_sweeps() {
  sim::DatasetSpec spec = sim::DatasetSpec::defaults(sim::DatasetPreset::kNuscenesLike);
  spec.sweeps = 4;
  return sim::make_sequence(spec, "test", 0);
}

class LabelFreeStreamModes : public ::testing::TestWithParam<bool> {};

// Concurrent (the default: stages side by side, each sweep's clusters kept for its second pair) and one stage after
// another: both give the flows of the whole to the last bit.
TEST_P(LabelFreeStreamModes, GivesTheFlowsOfThePipelinePairByPair) {
  const sim::SimulatedSequence seq = four_sweeps();
  StreamOptions o = label_free();
  o.concurrent = GetParam();
  // The whole, as `infer LOG_DIR --ego-motion odometry` makes it: the odometry over every sweep first, then each
  // pair on its own, its ground found again for each pair, the odometry's motion as its poses.
  registration::Odometry odometry(o.odometry);
  for (const auto& sweep : seq.sweeps) odometry.register_sweep(sweep.xyz);
  LabelFreeStream stream(o);
  EXPECT_FALSE(stream.push(seq.sweeps[0].xyz).has_value());
  for (std::size_t k = 1; k < seq.sweeps.size(); ++k) {
    const std::optional<StreamPair> got = stream.push(seq.sweeps[k].xyz);
    ASSERT_TRUE(got.has_value());
    core::FramePair pair;
    pair.pos1 = seq.sweeps[k - 1].xyz;
    pair.pos2 = seq.sweeps[k].xyz;
    pair.ego_motion = io::relative_motion(odometry.poses()[k - 1], odometry.poses()[k]);
    registration::EgoMotionOptions poses;
    poses.source = registration::EgoMotion::kPoses;
    FlowPrediction expected = predict_rigid(pair, o.ground, poses);
    refine_prediction(pair, expected, o.ground, o.refine);
    EXPECT_EQ((got->prediction.flow - expected.flow).cwiseAbs().maxCoeff(), 0.f) << "pair " << k;
    EXPECT_EQ(got->prediction.ground, expected.ground);
    EXPECT_TRUE(got->pair.ego_motion->isApprox(*pair.ego_motion));
    // And the flow is a flow: the non-ground points land within centimetres of the truth on average.
    const core::Points& truth = *seq.pairs[k - 1].flow;
    double error = 0;
    std::int64_t scored = 0;
    for (Eigen::Index i = 0; i < truth.rows(); ++i) {
      if (got->prediction.ground[static_cast<std::size_t>(i)]) continue;
      error += (got->prediction.flow.row(i) - truth.row(i)).norm();
      ++scored;
    }
    EXPECT_LT(error / static_cast<double>(scored), 0.1) << "pair " << k;
  }
  EXPECT_EQ(stream.poses().size(), seq.sweeps.size());
}

INSTANTIATE_TEST_SUITE_P(ConcurrentAndInTurn, LabelFreeStreamModes, ::testing::Bool());

// Registered beside its ground, a sweep the ground removal leaves empty must still not reach the odometry.
TEST(LabelFreeStream, ASweepWithoutNonGroundPointsLeavesTheOdometryAsItWas) {
  const sim::SimulatedSequence seq = four_sweeps();
  LabelFreeStream stream(label_free());
  stream.push(seq.sweeps[0].xyz);
  core::Points flat(2000, 3);
  for (Eigen::Index i = 0; i < flat.rows(); ++i) {
    flat.row(i) << static_cast<float>(i % 50) * 0.5f - 12.f, static_cast<float>(i / 50) * 0.5f - 10.f, -1.7f;
  }
  EXPECT_THROW(stream.push(flat), core::Error);
  EXPECT_EQ(stream.poses().size(), 1u);
  const std::optional<StreamPair> next = stream.push(seq.sweeps[1].xyz);
  ASSERT_TRUE(next.has_value());
  EXPECT_EQ(next->pair.pos1.rows(), seq.sweeps[0].xyz.rows());
  EXPECT_EQ(stream.poses().size(), 2u);
}

TEST(LabelFreeStream, AnEmptySweepIsAnErrorThatLeavesTheStreamAsItWas) {
  const sim::SimulatedSequence seq = four_sweeps();
  LabelFreeStream stream(label_free());
  stream.push(seq.sweeps[0].xyz);
  EXPECT_THROW(stream.push(core::Points(0, 3)), core::Error);
  EXPECT_EQ(stream.poses().size(), 1u);
  const std::optional<StreamPair> next = stream.push(seq.sweeps[1].xyz);
  ASSERT_TRUE(next.has_value());
  EXPECT_EQ(next->pair.pos1.rows(), seq.sweeps[0].xyz.rows());
}

TEST(LabelFreeStream, RejectsGroundLabelsAndANetworksRefinement) {
  StreamOptions labels = label_free();
  labels.ground.method = data::GroundRemoval::kLabels;
  EXPECT_THROW(LabelFreeStream{labels}, core::ConfigError);
  StreamOptions tto = label_free();
  tto.refine.method = Refinement::kTtoClusters;
  EXPECT_THROW(LabelFreeStream{tto}, core::ConfigError);
}

}  // namespace
}  // namespace sceneflow::infer
