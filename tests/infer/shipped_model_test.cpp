// The shipped models, run as models/README.md says, on scenes they were not trained on (seed 77; the kitti-like
// models were trained on seed 2024, the flying one on seeds 100-102): each must keep the skill measured on its
// test or validation split.
#include <gtest/gtest.h>

#include "sceneflow/infer/refine.hpp"
#include "sceneflow/metrics/flow_metrics.hpp"
#include "sceneflow/nn/model_file.hpp"
#include "sceneflow/sim/dataset.hpp"

namespace sceneflow::infer {
namespace {

// Mean end-point error over the non-ground frame-1 points.
double non_ground_epe(const core::FramePair& pair, const core::Points& flow) {
  const auto& ground = pair.labels.at("ground");
  double sum = 0.0;
  std::int64_t n = 0;
  for (Eigen::Index i = 0; i < flow.rows(); ++i) {
    if (ground[static_cast<std::size_t>(i)]) continue;
    sum += (flow.row(i) - pair.flow->row(i)).norm();
    ++n;
  }
  return sum / static_cast<double>(n);
}

// Kitti-like scene s of seed 77 (the models were trained on seed 2024).
core::FramePair unseen_scene(int s) {
  sim::DatasetSpec spec = sim::DatasetSpec::defaults(sim::DatasetPreset::kKittiLike);
  spec.seed = 77;
  return sim::make_scene(spec, "test", s);
}

// The patch protocol the kitti-like models were trained for, ground removed by labels.
InferenceOptions patch_options() {
  InferenceOptions options;
  options.protocol = Protocol::kPatches;
  options.num_points = 1024;
  options.ground.method = data::GroundRemoval::kLabels;
  return options;
}

TEST(ShippedModel, TheResidualModelBeatsTheExactEgoMotionOnUnseenKittiLikeScenes) {
  nn::FlowNet3D model = nn::load_model(SCENEFLOW_MODELS_DIR "/flownet3d-kitti-residual-gate.pt");
  InferenceOptions options = patch_options();
  options.ego.source = registration::EgoMotion::kPoses;
  RefineOptions guided;
  guided.method = Refinement::kClusters;
  guided.clusters.min_estimated_motion = 0.03;
  double ego = 0.0, network = 0.0, refined = 0.0;
  const int scenes = 3;
  for (int s = 0; s < scenes; ++s) {
    const core::FramePair pair = unseen_scene(s);
    ASSERT_TRUE(pair.flow && pair.ego_motion);
    ego += non_ground_epe(pair, predict_rigid(pair, options.ground, options.ego).flow) / scenes;
    FlowPrediction p = predict_flow(model, pair, options);
    network += non_ground_epe(pair, p.flow) / scenes;
    refine_prediction(pair, p, options.ground, guided);
    refined += non_ground_epe(pair, p.flow) / scenes;
  }
  RecordProperty("ego", std::to_string(ego));
  RecordProperty("network", std::to_string(network));
  RecordProperty("refined", std::to_string(refined));
  EXPECT_LT(network, 0.95 * ego) << "network " << network << ", ego motion " << ego;
  EXPECT_LT(refined, 0.75 * ego) << "guided clusters " << refined << ", ego motion " << ego;
}

// The label-free residual model (p8) under the exact ego motion and its hard gate: on the test split it has 60 %
// of the ego motion's error.
TEST(ShippedModel, TheLabelFreeResidualModelBeatsTheExactEgoMotionOnUnseenKittiLikeScenes) {
  nn::FlowNet3D model = nn::load_model(SCENEFLOW_MODELS_DIR "/flownet3d-kitti-residual-label-free.pt");
  InferenceOptions options = patch_options();
  options.ego.source = registration::EgoMotion::kPoses;
  options.gate_threshold = 0.5;
  double ego = 0.0, network = 0.0;
  const int scenes = 3;
  for (int s = 0; s < scenes; ++s) {
    const core::FramePair pair = unseen_scene(s);
    ego += non_ground_epe(pair, predict_rigid(pair, options.ground, options.ego).flow) / scenes;
    network += non_ground_epe(pair, predict_flow(model, pair, options).flow) / scenes;
  }
  RecordProperty("ego", std::to_string(ego));
  RecordProperty("network", std::to_string(network));
  EXPECT_LT(network, 0.85 * ego) << "network " << network << ", ego motion " << ego;
}

// The label-free raw-mode model (raw1), no ego-motion stage: on the test split it has 28 % of zero flow's error
// and half of the training split's mean flow's.
TEST(ShippedModel, TheLabelFreeRawModelLearnedEachScenesMotionOnUnseenKittiLikeScenes) {
  nn::FlowNet3D model = nn::load_model(SCENEFLOW_MODELS_DIR "/flownet3d-kitti-raw-label-free.pt");
  InferenceOptions options = patch_options();
  double zero = 0.0, network = 0.0;
  const int scenes = 3;
  for (int s = 0; s < scenes; ++s) {
    const core::FramePair pair = unseen_scene(s);
    ASSERT_TRUE(pair.flow);
    zero += non_ground_epe(pair, core::Points::Zero(pair.pos1.rows(), 3)) / scenes;
    network += non_ground_epe(pair, predict_flow(model, pair, options).flow) / scenes;
  }
  RecordProperty("zero", std::to_string(zero));
  RecordProperty("network", std::to_string(network));
  EXPECT_LT(network, 0.5 * zero) << "network " << network << ", zero flow " << zero;
}

// The flying pre-trained model with its colour features, on flying pairs of another seed: on the 100 validation
// pairs of seed 0 it has 48 % of zero flow's error. Scored as `eval` does, on the valid points only (those
// whose motion frame 2 shows).
TEST(ShippedModel, ThePretrainedModelHalvesZeroFlowOnUnseenFlyingPairs) {
  nn::FlowNet3D model = nn::load_model(SCENEFLOW_MODELS_DIR "/flownet3d-flying-small.pt");
  sim::DatasetSpec spec = sim::DatasetSpec::defaults(sim::DatasetPreset::kFlying);
  spec.seed = 77;
  InferenceOptions options;
  options.protocol = Protocol::kInterpolate;
  options.num_points = 1024;
  options.sampling = Sampling::kRandom;
  options.features = data::InputFeatures::kColor;
  metrics::FlowErrorSums zero_sums, network_sums;
  for (int s = 0; s < 6; ++s) {
    const core::FramePair pair = sim::make_scene(spec, "val", s);
    ASSERT_TRUE(pair.flow && pair.color1 && pair.labels.count("valid"));
    const auto& valid = pair.labels.at("valid");
    const std::vector<std::uint8_t> mask(valid.begin(), valid.end());
    const core::Points flow = predict_flow(model, pair, options).flow;
    zero_sums.add(metrics::flow_error_sums(core::Points::Zero(flow.rows(), 3), *pair.flow, &mask));
    network_sums.add(metrics::flow_error_sums(flow, *pair.flow, &mask));
  }
  ASSERT_GT(zero_sums.count, 0);
  const double zero = zero_sums.epe(), network = network_sums.epe();
  RecordProperty("zero", std::to_string(zero));
  RecordProperty("network", std::to_string(network));
  EXPECT_LT(network, 0.6 * zero) << "network " << network << ", zero flow " << zero;
}

}  // namespace
}  // namespace sceneflow::infer
