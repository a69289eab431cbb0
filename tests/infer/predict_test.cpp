#include "sceneflow/infer/predict.hpp"

#include <ATen/ATen.h>
#include <gtest/gtest.h>
#include <torch/csrc/autograd/grad_mode.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <memory>
#include <random>
#include <utility>

#include "nn/small_model.hpp"
#include "sceneflow/core/error.hpp"
#include "support/rigid_motions.hpp"

namespace sceneflow::infer {
namespace {

core::Points random_cloud(std::int64_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(-4.f, 4.f);
  core::Points p(n, 3);
  for (std::int64_t i = 0; i < n; ++i) p.row(i) << u(rng), u(rng), 0.25f * u(rng);
  return p;
}

core::FramePair moved_pair(std::int64_t n1, std::int64_t n2, std::uint64_t seed) {
  core::FramePair pair;
  pair.pos1 = random_cloud(n1, seed);
  pair.pos2 = random_cloud(n2, seed + 1);
  return pair;
}

// Frame-1 points 0, 8, 16, ... labelled ground; no frame-2 ground.
void mark_every_eighth_point_ground(core::FramePair& pair) {
  pair.labels["ground"].assign(static_cast<std::size_t>(pair.pos1.rows()), 0);
  pair.labels2["ground"].assign(static_cast<std::size_t>(pair.pos2.rows()), 0);
  for (std::size_t i = 0; i < pair.labels["ground"].size(); i += 8) pair.labels["ground"][i] = 1;
}

nn::FlowNet3D small_model() {
  nn::FlowNet3D model(test::small_options());
  test::randomize_batch_norm(model, 5);
  model->eval();
  return model;
}

// One window of each frame as the network's [1,n,3] inputs, centred on the mean of the whole frame-1 cloud.
std::pair<at::Tensor, at::Tensor> centred_windows(const core::FramePair& pair, std::int64_t start1, std::int64_t start2,
                                                  std::int64_t n) {
  const Eigen::Vector3f mean = pair.pos1.colwise().mean().transpose();
  core::Points a = pair.pos1.middleRows(start1, n), b = pair.pos2.middleRows(start2, n);
  a.rowwise() -= mean.transpose();
  b.rowwise() -= mean.transpose();
  return {at::from_blob(a.data(), {1, n, 3}, at::kFloat).clone(),
          at::from_blob(b.data(), {1, n, 3}, at::kFloat).clone()};
}

// Independent reference for one window: centre on the mean of the whole frame-1
// cloud and run the network directly.
at::Tensor reference_window(nn::FlowNet3D& model, const core::FramePair& pair, std::int64_t start1,
                            std::int64_t start2, std::int64_t n) {
  at::NoGradGuard no_grad;
  const auto [ta, tb] = centred_windows(pair, start1, start2, n);
  return model->forward(ta, tb)[0];
}

void expect_rows_match(const core::Points& flow, std::int64_t first, const at::Tensor& reference) {
  for (std::int64_t i = 0; i < reference.size(0); ++i) {
    for (int c = 0; c < 3; ++c) {
      ASSERT_NEAR(flow(first + i, c), reference[i][c].item<float>(), 1e-4f) << "point " << first + i;
    }
  }
}

TEST(PredictFlow, ChunksMatchDirectRunsAndDropTheTail) {
  nn::FlowNet3D model = small_model();
  const core::FramePair pair = moved_pair(300, 280, 1);
  InferenceOptions options;
  options.protocol = Protocol::kChunks;
  options.num_points = 128;
  const FlowPrediction p = predict_flow(model, pair, options);
  // Windows [0,128) and [128,256) fit in both clouds; [256,300) is the dropped tail.
  for (std::int64_t i = 0; i < 300; ++i) EXPECT_EQ(p.predicted[static_cast<std::size_t>(i)], i < 256) << i;
  expect_rows_match(p.flow, 0, reference_window(model, pair, 0, 0, 128));
  expect_rows_match(p.flow, 128, reference_window(model, pair, 128, 128, 128));
}

TEST(PredictFlow, ASecondPassAddsTheFlowPredictedFromFrameOneMovedByTheFirst) {
  nn::FlowNet3D model = small_model();
  const core::FramePair pair = moved_pair(256, 256, 4);
  InferenceOptions options;
  options.protocol = Protocol::kChunks;
  options.num_points = 128;
  options.passes = 2;
  const FlowPrediction p = predict_flow(model, pair, options);

  // Reference: each window centred on the mean of the whole frame 1, run directly, then run again from frame 1
  // moved by that flow.
  at::NoGradGuard no_grad;
  for (std::int64_t start : {0, 128}) {
    const auto [ta, tb] = centred_windows(pair, start, start, 128);
    const at::Tensor first = model->forward(ta, tb);
    const at::Tensor second = model->forward(ta + first, tb);
    ASSERT_GT((second - first).abs().max().item<float>(), 1e-3f);  // the second pass sees a different input
    expect_rows_match(p.flow, start, (first + second)[0]);
  }

  options.passes = 0;
  EXPECT_THROW(predict_flow(model, pair, options), core::ConfigError);
}

core::Points random_colors(std::int64_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  core::Points c(n, 3);
  for (std::int64_t i = 0; i < n; ++i) c.row(i) << u(rng), u(rng), u(rng);
  return c;
}

// moved_pair with random colours on both frames.
core::FramePair colored_pair(std::int64_t n1, std::int64_t n2, std::uint64_t seed) {
  core::FramePair pair = moved_pair(n1, n2, seed);
  pair.color1 = random_colors(n1, seed + 1);
  pair.color2 = random_colors(n2, seed + 2);
  return pair;
}

at::Tensor rows_tensor(const core::Points& points, std::int64_t first, std::int64_t n) {
  core::Points rows = points.middleRows(first, n);
  return at::from_blob(rows.data(), {1, n, 3}, at::kFloat).clone();
}

TEST(PredictFlow, ColourFeaturesReachTheNetworkWithTheirPointsInEveryPass) {
  nn::FlowNet3D model = small_model();
  const core::FramePair pair = colored_pair(256, 256, 9);
  InferenceOptions options;
  options.protocol = Protocol::kChunks;
  options.num_points = 128;
  options.passes = 2;
  options.features = data::InputFeatures::kColor;
  const FlowPrediction p = predict_flow(model, pair, options);
  options.features = data::InputFeatures::kNone;
  const FlowPrediction zeros = predict_flow(model, pair, options);
  EXPECT_GT((p.flow - zeros.flow).cwiseAbs().maxCoeff(), 1e-3f);  // the colours change what the network says

  // Reference: each window run directly with its points' colours, the second pass from frame 1 moved by the first
  // and still carrying frame 1's colours.
  at::NoGradGuard no_grad;
  for (std::int64_t start : {0, 128}) {
    const auto [ta, tb] = centred_windows(pair, start, start, 128);
    const at::Tensor ca = rows_tensor(*pair.color1, start, 128), cb = rows_tensor(*pair.color2, start, 128);
    const at::Tensor first = model->forward(ta, tb, ca, cb);
    const at::Tensor second = model->forward(ta + first, tb, ca, cb);
    expect_rows_match(p.flow, start, (first + second)[0]);
  }
}

TEST(PredictFlow, ColourFeaturesFollowThePatchesAndAreRequiredWhenAskedFor) {
  nn::FlowNet3D model = small_model();
  core::FramePair pair = colored_pair(500, 450, 12);
  InferenceOptions options;
  options.protocol = Protocol::kPatches;
  options.num_points = 128;
  options.features = data::InputFeatures::kColor;
  const FlowPrediction p = predict_flow(model, pair, options);
  // The first seed's patch (point 0), run directly with the colours of its points.
  const data::Indices idx1 = data::nearest_indices(pair.pos1, pair.pos1.row(0).transpose(), 128);
  const data::Indices idx2 = data::nearest_indices(pair.pos2, pair.pos1.row(0).transpose(), 128);
  core::Points a = core::select_rows(pair.pos1, idx1), b = core::select_rows(pair.pos2, idx2);
  core::Points ca = core::select_rows(*pair.color1, idx1), cb = core::select_rows(*pair.color2, idx2);
  const Eigen::RowVector3f mean = a.colwise().mean();
  a.rowwise() -= mean;
  b.rowwise() -= mean;
  at::NoGradGuard no_grad;
  const at::Tensor direct = model->forward(rows_tensor(a, 0, 128), rows_tensor(b, 0, 128), rows_tensor(ca, 0, 128),
                                           rows_tensor(cb, 0, 128))[0];
  const auto row0 = std::find(idx1.begin(), idx1.end(), 0) - idx1.begin();
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(p.flow(0, c), direct[row0][c].item<float>(), 1e-4f);

  pair.color2.reset();
  EXPECT_THROW(predict_flow(model, pair, options), core::Error);
  pair.color2 = random_colors(449, 15);  // one row short of frame 2
  EXPECT_THROW(predict_flow(model, pair, options), core::Error);
  EXPECT_EQ(data::parse_input_features("color", "features"), data::InputFeatures::kColor);
  EXPECT_THROW(data::parse_input_features("rgb", "features"), core::ConfigError);
}

// A pair with poses (frame 2 moved by `ego`) and 128-point patches under those poses: what a wanted mask needs.
struct PosedPatches {
  core::FramePair pair;
  registration::RigidMotion ego;
  InferenceOptions options;
};

PosedPatches posed_patches() {
  PosedPatches c;
  c.pair = moved_pair(600, 550, 21);
  c.ego = test::yaw_motion(0.03f, Eigen::Vector3f(0.4f, -0.1f, 0.f));
  c.pair.ego_motion = c.ego.matrix();
  c.options.protocol = Protocol::kPatches;
  c.options.num_points = 128;
  c.options.ego.source = registration::EgoMotion::kPoses;
  return c;
}

TEST(PredictFlow, AWantedMaskRunsTheNetworkThereAndGivesTheRestTheEgoFlow) {
  nn::FlowNet3D model = small_model();
  auto [pair, ego, options] = posed_patches();
  NetworkInput input = network_input(pair, options);
  // The points with x < -2 are wanted: a corner of the frame, as a moving object would be.
  input.wanted.assign(input.domain1.size(), 0);
  for (std::size_t k = 0; k < input.domain1.size(); ++k) input.wanted[k] = input.uncentred1(static_cast<Eigen::Index>(k), 0) < -2.f;
  const FlowPrediction p = predict_flow(model, pair, input, options);
  const core::Points ego_flow = registration::ego_flow(pair.pos1, ego);
  const FlowPrediction all = predict_flow(model, pair, network_input(pair, options), options);
  std::int64_t wanted = 0;
  for (std::size_t k = 0; k < input.domain1.size(); ++k) {
    const auto i = static_cast<Eigen::Index>(input.keep1[static_cast<std::size_t>(input.domain1[k])]);
    EXPECT_EQ(p.predicted[static_cast<std::size_t>(i)], 1);
    EXPECT_EQ(p.from_network[static_cast<std::size_t>(i)], input.wanted[k]) << "point " << i;
    if (input.wanted[k]) {
      ++wanted;
      EXPECT_TRUE(p.flow.row(i).allFinite());
    } else {
      EXPECT_EQ((p.flow.row(i) - ego_flow.row(i)).cwiseAbs().maxCoeff(), 0.f) << "point " << i;
    }
  }
  EXPECT_GT(wanted, 50);
  // The network did speak where wanted: its flow departs from the ego flow there (a random network's residual).
  double departure = 0;
  for (Eigen::Index i = 0; i < pair.pos1.rows(); ++i) {
    if (p.from_network[static_cast<std::size_t>(i)]) departure += (p.flow.row(i) - ego_flow.row(i)).norm();
  }
  EXPECT_GT(departure / static_cast<double>(wanted), 1e-3);
  EXPECT_EQ(std::count(all.from_network.begin(), all.from_network.end(), 1), pair.pos1.rows());
  // Nothing wanted: the ego flow everywhere, no network.
  NetworkInput none = network_input(pair, options);
  none.wanted.assign(none.domain1.size(), 0);
  const FlowPrediction rigid = predict_flow(model, pair, none, options);
  EXPECT_EQ((rigid.flow - ego_flow).cwiseAbs().maxCoeff(), 0.f);
  EXPECT_EQ(std::count(rigid.from_network.begin(), rigid.from_network.end(), 1), 0);
  // A mask of another size, another protocol, or no ego motion to give the rest: refused.
  NetworkInput short_mask = network_input(pair, options);
  short_mask.wanted.assign(short_mask.domain1.size() - 1, 1);
  EXPECT_THROW(predict_flow(model, pair, short_mask, options), core::Error);
  InferenceOptions chunks = options;
  chunks.protocol = Protocol::kChunks;
  EXPECT_THROW(predict_flow(model, pair, input, chunks), core::ConfigError);
  InferenceOptions raw = options;
  raw.ego.source = registration::EgoMotion::kNone;
  NetworkInput uncompensated = network_input(pair, raw);
  uncompensated.wanted.assign(uncompensated.domain1.size(), 1);
  EXPECT_THROW(predict_flow(model, pair, uncompensated, raw), core::ConfigError);
}

TEST(PredictFlow, APointWantedIfCoveredTakesTheNetworkFlowOnlyInsideAPatch) {
  nn::FlowNet3D model = small_model();
  auto [pair, ego, options] = posed_patches();
  NetworkInput input = network_input(pair, options);
  // A wanted corner (x < -2); the rest is taken where the corner's patches (128 of 600 points, about 2 m across)
  // reach, and far from it (x > 1) no patch is seeded.
  input.wanted.assign(input.domain1.size(), NetworkInput::kWantedIfCovered);
  for (std::size_t k = 0; k < input.domain1.size(); ++k) {
    if (input.uncentred1(static_cast<Eigen::Index>(k), 0) < -2.f) input.wanted[k] = NetworkInput::kWanted;
  }
  const FlowPrediction p = predict_flow(model, pair, input, options);
  const core::Points ego_flow = registration::ego_flow(pair.pos1, ego);
  std::int64_t taken = 0, far = 0;
  for (std::size_t k = 0; k < input.domain1.size(); ++k) {
    const auto i = static_cast<Eigen::Index>(input.keep1[static_cast<std::size_t>(input.domain1[k])]);
    const bool network = p.from_network[static_cast<std::size_t>(i)] == 1;
    EXPECT_EQ(p.predicted[static_cast<std::size_t>(i)], 1);
    if (input.wanted[k] == NetworkInput::kWanted) {
      EXPECT_TRUE(network) << "point " << i;
    } else if (network) {
      ++taken;
    }
    if (!network) EXPECT_EQ((p.flow.row(i) - ego_flow.row(i)).cwiseAbs().maxCoeff(), 0.f) << "point " << i;
    if (input.uncentred1(static_cast<Eigen::Index>(k), 0) > 1.f) {
      ++far;
      EXPECT_FALSE(network) << "point " << i;
    }
  }
  EXPECT_GT(taken, 20);
  EXPECT_GT(far, 100);
  // Nothing but points wanted if covered: no patch, the ego flow everywhere.
  input.wanted.assign(input.domain1.size(), NetworkInput::kWantedIfCovered);
  const FlowPrediction none = predict_flow(model, pair, input, options);
  EXPECT_EQ((none.flow - ego_flow).cwiseAbs().maxCoeff(), 0.f);
  EXPECT_EQ(std::count(none.from_network.begin(), none.from_network.end(), 1), 0);
}

TEST(NetworkInput, FromFramesGivenBeforehandIsTheSameAndRefusesThoseOfAnotherPair) {
  core::FramePair pair = moved_pair(600, 550, 23);
  mark_every_eighth_point_ground(pair);
  InferenceOptions options;
  options.protocol = Protocol::kPatches;
  options.ground.method = data::GroundRemoval::kLabels;
  options.ego.source = registration::EgoMotion::kIcp;
  const NetworkInput plain = network_input(pair, options);
  NetworkFrames frames = network_frames(pair, options);
  EXPECT_EQ(frames.keep1, plain.keep1);
  EXPECT_EQ(frames.keep2, plain.keep2);
  frames.index2 = std::make_shared<const registration::PointIndex>(core::select_rows(pair.pos2, frames.keep2));
  const registration::PointIndex* given = frames.index2.get();
  const NetworkInput from = network_input(pair, options, frames);
  EXPECT_EQ(from.index2.get(), given);  // ICP registered onto the given kd-tree, which the input keeps
  EXPECT_EQ(from.ego->matrix(), plain.ego->matrix());
  EXPECT_EQ(from.ego_fit->inlier_share, plain.ego_fit->inlier_share);
  EXPECT_EQ(from.pos1, plain.pos1);
  EXPECT_EQ(from.pos2, plain.pos2);
  EXPECT_EQ(from.domain1, plain.domain1);
  NetworkFrames outside = frames;
  outside.keep1.push_back(pair.pos1.rows());
  EXPECT_THROW(network_input(pair, options, outside), core::Error);
  NetworkFrames other_tree = frames;
  other_tree.index2 = std::make_shared<const registration::PointIndex>(core::Points(pair.pos2.topRows(100)));
  EXPECT_THROW(network_input(pair, options, other_tree), core::Error);
  NetworkFrames empty = frames;
  empty.keep2.clear();
  empty.index2.reset();
  EXPECT_THROW(network_input(pair, options, empty), core::Error);
}

TEST(PredictFlow, AGateThresholdZeroesEveryPointWhoseGateIsBelowItAndKeepsTheRest) {
  nn::FlowNet3D model(test::small_options().motion_gate(true));
  test::randomize_batch_norm(model, 5);
  {
    at::NoGradGuard no_grad;
    model->gate->weight(0).normal_(0.0, 0.5);  // a gate that differs from point to point
    model->gate->bias(0).zero_();
  }
  model->eval();
  const core::FramePair pair = moved_pair(128, 128, 3);
  InferenceOptions options;
  options.protocol = Protocol::kChunks;
  options.num_points = 128;

  // Reference: the soft-gated flow and the gate of the single window, straight from the network.
  at::Tensor flow, gate;
  {
    at::NoGradGuard no_grad;
    const Eigen::Vector3f mean = pair.pos1.colwise().mean().transpose();
    core::Points a = pair.pos1, b = pair.pos2;
    a.rowwise() -= mean.transpose();
    b.rowwise() -= mean.transpose();
    const nn::FlowNet3DOutput out = model->forward_parts(at::from_blob(a.data(), {1, 128, 3}, at::kFloat).clone(),
                                                         at::from_blob(b.data(), {1, 128, 3}, at::kFloat).clone());
    flow = out.flow[0];
    gate = at::sigmoid(out.gate_logit[0]);
  }
  // Halfway between the two middle gates, so that no point lies at the threshold, where the last bits of a
  // differently ordered sum could put it on either side.
  const at::Tensor sorted = std::get<0>(gate.flatten().sort());
  const double threshold = 0.5 * (sorted[63].item<double>() + sorted[64].item<double>());
  options.gate_threshold = threshold;
  const FlowPrediction p = predict_flow(model, pair, options);
  int closed = 0;
  for (std::int64_t i = 0; i < 128; ++i) {
    const bool open = gate[i].item<double>() >= threshold;
    closed += open ? 0 : 1;
    for (int c = 0; c < 3; ++c) {
      ASSERT_NEAR(p.flow(i, c), open ? flow[i][c].item<float>() : 0.f, 1e-5f) << "point " << i;
    }
  }
  EXPECT_GT(closed, 40);
  EXPECT_LT(closed, 88);

  nn::FlowNet3D ungated = small_model();
  EXPECT_THROW(predict_flow(ungated, pair, options), core::ConfigError);
}

TEST(PredictFlow, ChunksAllCoversTheTailWithAnEndAlignedWindow) {
  nn::FlowNet3D model = small_model();
  const core::FramePair pair = moved_pair(300, 280, 2);
  InferenceOptions options;
  options.protocol = Protocol::kChunksAll;
  options.num_points = 128;
  options.batch_size = 2;  // the three windows run as a batch of 2 and a batch of 1
  const FlowPrediction p = predict_flow(model, pair, options);
  for (auto v : p.predicted) EXPECT_EQ(v, 1);
  const at::Tensor tail = reference_window(model, pair, 300 - 128, 280 - 128, 128);
  // Points 256..299 come from the last window (their rows 84..127 in it).
  expect_rows_match(p.flow, 256, tail.slice(0, 256 - (300 - 128)));
  expect_rows_match(p.flow, 0, reference_window(model, pair, 0, 0, 128));
}

TEST(PredictFlow, InterpolationGivesEveryPointAFlowAndExactValuesAtSampledPoints) {
  nn::FlowNet3D model = small_model();
  const core::FramePair pair = moved_pair(400, 350, 3);
  InferenceOptions options;
  options.num_points = 128;
  options.sampling = Sampling::kRandom;
  options.seed = 17;
  const FlowPrediction p = predict_flow(model, pair, options);
  for (auto v : p.predicted) EXPECT_EQ(v, 1);
  EXPECT_TRUE(p.flow.allFinite());

  // Reference: the same random draws, the network run directly on the sampled points; a sampled point is at
  // distance 0 from itself, so interpolation must return the network's value there.
  std::mt19937_64 rng(17);
  const data::Indices idx1 = data::random_subsample(400, 128, rng);
  const data::Indices idx2 = data::random_subsample(350, 128, rng);
  const Eigen::Vector3f mean = pair.pos1.colwise().mean().transpose();
  core::Points a = core::select_rows(pair.pos1, idx1), b = core::select_rows(pair.pos2, idx2);
  a.rowwise() -= mean.transpose();
  b.rowwise() -= mean.transpose();
  at::NoGradGuard no_grad;
  const at::Tensor direct = model->forward(at::from_blob(a.data(), {1, 128, 3}, at::kFloat).clone(),
                                           at::from_blob(b.data(), {1, 128, 3}, at::kFloat).clone())[0];
  for (std::size_t i = 0; i < idx1.size(); ++i) {
    for (int c = 0; c < 3; ++c) {
      ASSERT_NEAR(p.flow(idx1[i], c), direct[static_cast<std::int64_t>(i)][c].item<float>(), 1e-4f);
    }
  }
}

TEST(PredictFlow, GroundGetsTheRigidMotionOfTheRest) {
  nn::FlowNet3D model = small_model();
  core::FramePair pair = moved_pair(256, 256, 4);
  mark_every_eighth_point_ground(pair);
  InferenceOptions options;
  options.protocol = Protocol::kChunksAll;
  options.num_points = 128;
  options.ground.method = data::GroundRemoval::kLabels;
  const FlowPrediction rigid = predict_flow(model, pair, options);
  for (int i = 0; i < 256; ++i) EXPECT_EQ(rigid.ground[static_cast<std::size_t>(i)], i % 8 == 0);

  std::vector<std::int64_t> rest, ground;
  for (std::int64_t i = 0; i < 256; ++i) (i % 8 == 0 ? ground : rest).push_back(i);
  const core::Points from = core::select_rows(pair.pos1, rest);
  const RigidMotion motion = fit_rigid_motion(from, from + core::select_rows(rigid.flow, rest));
  const core::Points g = core::select_rows(pair.pos1, ground);
  const core::Points expected = motion.apply(g) - g;
  EXPECT_TRUE(core::select_rows(rigid.flow, ground).isApprox(expected, 1e-4f));

  options.ground_flow = GroundFlow::kZero;
  const FlowPrediction zero = predict_flow(model, pair, options);
  EXPECT_TRUE(core::select_rows(zero.flow, ground).isZero());
}

TEST(FitRigidMotion, RecoversRotationAndTranslation) {
  const core::Points from = random_cloud(50, 9);
  const Eigen::Matrix3f r = Eigen::AngleAxisf(0.3f, Eigen::Vector3f(0.2f, 0.1f, 1.f).normalized()).toRotationMatrix();
  RigidMotion truth;
  truth.rotation = r;
  truth.translation = Eigen::Vector3f(1.f, -2.f, 0.5f);
  const RigidMotion fitted = fit_rigid_motion(from, truth.apply(from));
  EXPECT_TRUE(fitted.rotation.isApprox(r, 1e-4f));
  EXPECT_TRUE(fitted.translation.isApprox(truth.translation, 1e-4f));
}

TEST(PredictFlow, EmptyFrameAndBadProtocolAreErrors) {
  nn::FlowNet3D model = small_model();
  core::FramePair pair = moved_pair(100, 100, 5);
  pair.pos2.resize(0, 3);
  EXPECT_THROW(predict_flow(model, pair, InferenceOptions{}), core::Error);
  EXPECT_THROW(parse_protocol("windows"), core::ConfigError);
  EXPECT_EQ(parse_protocol("chunks-all"), Protocol::kChunksAll);
}

using test::yaw_motion;

TEST(PredictFlow, EgoCompensationRunsTheNetworkOnTheCompensatedPairAndComposesItsResidual) {
  nn::FlowNet3D model = small_model();
  core::FramePair pair = moved_pair(256, 256, 6);
  const RigidMotion ego = yaw_motion(0.05f, {0.9f, -0.1f, 0.02f});
  pair.pos2 = ego.apply(pair.pos2);
  pair.ego_motion = ego.matrix();
  mark_every_eighth_point_ground(pair);
  InferenceOptions options;
  options.protocol = Protocol::kChunksAll;
  options.num_points = 128;
  options.ground.method = data::GroundRemoval::kLabels;
  options.ego.source = registration::EgoMotion::kPoses;
  const FlowPrediction p = predict_flow(model, pair, options);
  ASSERT_TRUE(p.ego_motion.has_value());

  // Reference: the same network on the pair compensated by hand, without ego motion, then T·(p + r) − p.
  InferenceOptions plain = options;
  plain.ego.source = registration::EgoMotion::kNone;
  core::FramePair by_hand = pair;
  by_hand.pos2 = ego.inverse().apply(pair.pos2);
  const FlowPrediction residual = predict_flow(model, by_hand, plain);
  for (Eigen::Index i = 0; i < 256; ++i) {
    const Eigen::Vector3f p1 = pair.pos1.row(i).transpose();
    const Eigen::Vector3f expected =
        i % 8 == 0 ? Eigen::Vector3f(ego.rotation * p1 + ego.translation - p1)  // ground: ego flow only
                   : Eigen::Vector3f(ego.rotation * (p1 + residual.flow.row(i).transpose()) + ego.translation - p1);
    ASSERT_LT((p.flow.row(i).transpose() - expected).norm(), 1e-4f) << "point " << i;
  }
  // Without poses in the pair, `poses` is an error and `icp` estimates them.
  core::FramePair no_poses = pair;
  no_poses.ego_motion.reset();
  EXPECT_THROW(predict_flow(model, no_poses, options), core::Error);
}

TEST(PredictFlow, PatchesGiveEveryPointTheFlowOfItsNearestSeedsPatch) {
  nn::FlowNet3D model = small_model();
  const core::FramePair pair = moved_pair(500, 450, 7);
  InferenceOptions options;
  options.protocol = Protocol::kPatches;
  options.num_points = 128;
  options.batch_size = 3;
  const FlowPrediction p = predict_flow(model, pair, options);
  for (auto v : p.predicted) EXPECT_EQ(v, 1);
  EXPECT_TRUE(p.flow.allFinite());
  // Reference for the first seed (FPS starts at point 0 of the centred, ground-free cloud): its patch run
  // directly, centred on its own mean; point 0 is its seed, so it takes this patch's flow.
  const data::Indices idx1 = data::nearest_indices(pair.pos1, pair.pos1.row(0).transpose(), 128);
  const data::Indices idx2 = data::nearest_indices(pair.pos2, pair.pos1.row(0).transpose(), 128);
  core::Points a = core::select_rows(pair.pos1, idx1), b = core::select_rows(pair.pos2, idx2);
  const Eigen::RowVector3f mean = a.colwise().mean();
  a.rowwise() -= mean;
  b.rowwise() -= mean;
  at::NoGradGuard no_grad;
  const at::Tensor direct = model->forward(at::from_blob(a.data(), {1, 128, 3}, at::kFloat).clone(),
                                           at::from_blob(b.data(), {1, 128, 3}, at::kFloat).clone())[0];
  const auto row0 = std::find(idx1.begin(), idx1.end(), 0) - idx1.begin();
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(p.flow(0, c), direct[row0][c].item<float>(), 1e-4f);
  EXPECT_EQ(parse_protocol("patches"), Protocol::kPatches);
}

TEST(PredictFlow, PointsOutsideTheNetworksRangeGetTheEgoFlow) {
  nn::FlowNet3D model = small_model();
  core::FramePair pair = moved_pair(300, 300, 8);
  for (Eigen::Index i = 0; i < 300; i += 3) pair.pos1.row(i) *= 10.f;  // out to 40 m
  const RigidMotion ego = yaw_motion(0.02f, {0.5f, 0.f, 0.f});
  pair.pos2 = ego.apply(pair.pos2);
  pair.ego_motion = ego.matrix();
  InferenceOptions options;
  options.num_points = 64;
  options.ego.source = registration::EgoMotion::kPoses;
  options.max_range_m = 6.0;
  const FlowPrediction p = predict_flow(model, pair, options);
  std::int64_t far = 0;
  for (Eigen::Index i = 0; i < 300; ++i) {
    EXPECT_EQ(p.predicted[static_cast<std::size_t>(i)], 1);
    EXPECT_EQ(p.ground[static_cast<std::size_t>(i)], 0);
    // Only the points within the network's range carry its own flow (what --cluster-min-motion listens to).
    const bool near = pair.pos1.row(i).head<2>().norm() <= 6.f;
    EXPECT_EQ(p.from_network[static_cast<std::size_t>(i)], near ? 1 : 0) << i;
    if (near) continue;
    ++far;
    const Eigen::Vector3f q = pair.pos1.row(i).transpose();
    ASSERT_LT((p.flow.row(i).transpose() - (ego.rotation * q + ego.translation - q)).norm(), 1e-5f) << i;
  }
  EXPECT_GT(far, 50);
  options.max_range_m = 0.01;
  EXPECT_THROW(predict_flow(model, pair, options), core::Error);
}

}  // namespace
}  // namespace sceneflow::infer
