#include "sceneflow/infer/test_time.hpp"

#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include <random>

#include "nn/small_model.hpp"
#include "sceneflow/core/error.hpp"
#include "sceneflow/infer/refine.hpp"
#include "sceneflow/metrics/flow_metrics.hpp"

namespace sceneflow::infer {
namespace {

// Frame 2 is frame 1 moved by 0.1 m along x, point for point (well below the point spacing, so that the
// nearest neighbour of each moved point is its own image).
core::FramePair translated_pair(std::int64_t n) {
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<float> u(-3.f, 3.f);
  core::FramePair pair;
  pair.pos1.resize(n, 3);
  for (std::int64_t i = 0; i < n; ++i) pair.pos1.row(i) << u(rng), u(rng), 0.3f * u(rng);
  pair.flow = core::Points(n, 3);
  pair.flow->rowwise() = Eigen::RowVector3f(0.1f, 0.f, 0.f);
  pair.pos2 = pair.pos1 + *pair.flow;
  return pair;
}

nn::FlowNet3D small_model() {
  nn::FlowNet3D model(test::small_options().init_seed(2));
  test::randomize_batch_norm(model, 5);
  return model;
}

InferenceOptions whole_cloud(std::int64_t n) {
  InferenceOptions o;
  o.protocol = Protocol::kInterpolate;
  o.num_points = n;
  return o;
}

double epe(const FlowPrediction& p, const core::FramePair& pair) {
  return metrics::flow_error_sums(p.flow, *pair.flow).epe();
}

TEST(TestTime, CopyModelHasTheSameOutputAndOwnWeights) {
  nn::FlowNet3D model = small_model();
  nn::FlowNet3D copy = copy_model(model);
  const core::FramePair pair = translated_pair(128);
  const FlowPrediction a = predict_flow(model, pair, whole_cloud(128));
  const FlowPrediction b = predict_flow(copy, pair, whole_cloud(128));
  EXPECT_EQ((a.flow - b.flow).cwiseAbs().maxCoeff(), 0.f);
  {
    at::NoGradGuard no_grad;
    for (auto& p : copy->parameters()) p.add_(1.0);
  }
  const FlowPrediction again = predict_flow(model, pair, whole_cloud(128));
  EXPECT_EQ((a.flow - again.flow).cwiseAbs().maxCoeff(), 0.f);
}

TEST(TestTime, NoStepsPredictsAsTheNetworkDoes) {
  nn::FlowNet3D model = small_model();
  const core::FramePair pair = translated_pair(128);
  TestTimeOptions tto;
  tto.steps = 0;
  const FlowPrediction plain = predict_flow(model, pair, whole_cloud(128));
  const FlowPrediction tuned = predict_flow_test_time(model, pair, whole_cloud(128), tto);
  EXPECT_EQ((plain.flow - tuned.flow).cwiseAbs().maxCoeff(), 0.f);
}

TEST(TestTime, FineTuningOnThePairLowersItsObjectiveAndErrorWithoutTouchingTheModel) {
  nn::FlowNet3D model = small_model();
  const core::FramePair pair = translated_pair(128);
  const FlowPrediction before = predict_flow(model, pair, whole_cloud(128));
  TestTimeOptions tto;
  tto.steps = 40;
  tto.lr = 3e-3;
  tto.batch_size = 2;
  TestTimeStats stats;
  const FlowPrediction tuned = predict_flow_test_time(model, pair, whole_cloud(128), tto, &stats);
  EXPECT_FALSE(stats.diverged);
  EXPECT_LT(stats.last_loss, 0.5 * stats.first_loss);
  EXPECT_LT(epe(tuned, pair), 0.5 * epe(before, pair)) << epe(before, pair);
  const FlowPrediction after = predict_flow(model, pair, whole_cloud(128));
  EXPECT_EQ((before.flow - after.flow).cwiseAbs().maxCoeff(), 0.f);
}

TEST(TestTime, RefinementNamesAndBadOptions) {
  EXPECT_EQ(parse_refinement("tto", "--refine"), Refinement::kTto);
  EXPECT_EQ(parse_refinement("tto+clusters", "--refine"), Refinement::kTtoClusters);
  EXPECT_TRUE(uses_test_time(Refinement::kTtoClusters) && uses_clusters(Refinement::kTtoClusters));
  EXPECT_FALSE(uses_test_time(Refinement::kClusters));
  EXPECT_EQ(to_string(Refinement::kTtoClusters), "tto+clusters");
  for (const char* name : {"none", "clusters", "tto", "tto+clusters", "rigid", "rigid+clusters"}) {
    EXPECT_EQ(to_string(parse_refinement(name, "--refine")), name);
  }
  EXPECT_TRUE(uses_rigid(Refinement::kRigidClusters) && uses_clusters(Refinement::kRigidClusters));
  EXPECT_FALSE(uses_test_time(Refinement::kRigidClusters) || uses_rigid(Refinement::kClusters));
  EXPECT_TRUE(refines_flow(Refinement::kRigid) && refines_flow(Refinement::kTtoClusters));
  EXPECT_FALSE(refines_flow(Refinement::kTto) || refines_flow(Refinement::kNone));
  EXPECT_THROW(parse_refinement("rigid+tto", "--refine"), core::ConfigError);
  TestTimeOptions bad;
  bad.lr = -1;
  EXPECT_THROW(bad.validate(), core::ConfigError);
  bad = {};
  bad.batch_size = 0;
  EXPECT_THROW(bad.validate(), core::ConfigError);
}

}  // namespace
}  // namespace sceneflow::infer
