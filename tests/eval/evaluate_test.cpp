#include "sceneflow/eval/evaluate.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>

#include "sceneflow/core/error.hpp"
#include "sceneflow/io/scene_flow_npz.hpp"

namespace sceneflow::eval {
namespace {

namespace fs = std::filesystem;

// Four points with ground truth (1,0,0); point 3 is ground; point 1 moves.
core::FramePair four_points() {
  core::FramePair pair;
  pair.pos1 = core::Points::Zero(4, 3);
  for (int i = 0; i < 4; ++i) pair.pos1(i, 0) = static_cast<float>(i);
  pair.pos2 = pair.pos1;
  pair.flow = core::Points::Zero(4, 3);
  pair.flow->col(0).setConstant(1.f);
  pair.labels["ground"] = {0, 0, 0, 1};
  pair.labels2["ground"] = {0, 0, 0, 1};
  pair.labels["moving"] = {0, 1, 0, 0};
  return pair;
}

infer::FlowPrediction prediction(const core::Points& flow, std::vector<std::uint8_t> predicted,
                                 std::vector<std::uint8_t> ground) {
  infer::FlowPrediction p;
  p.flow = flow;
  p.predicted = std::move(predicted);
  p.ground = std::move(ground);
  return p;
}

TEST(EvaluatePair, ScoresPredictedNonGroundPointsAndSplitsMovingFromStatic) {
  const core::FramePair pair = four_points();
  core::Points flow = core::Points::Zero(4, 3);
  flow.row(0) << 1.f, 0.f, 0.f;   // exact
  flow.row(1) << 1.f, 0.2f, 0.f;  // error 0.2 (relative 0.2): outlier
  flow.row(2) << 5.f, 0.f, 0.f;   // not predicted: not scored
  const SceneResult s = evaluate_pair(pair, prediction(flow, {1, 1, 0, 1}, {0, 0, 0, 1}), {}, "a");
  EXPECT_EQ(s.all.count, 2);
  EXPECT_NEAR(s.all.epe(), 0.1, 1e-6);
  EXPECT_EQ(s.all.acc_strict, 1);
  EXPECT_EQ(s.all.outliers, 1);
  EXPECT_EQ(s.motion, MotionSource::kLabels);
  EXPECT_EQ(s.moving.count, 1);
  EXPECT_NEAR(s.moving.epe(), 0.2, 1e-6);
  EXPECT_EQ(s.statics.count, 1);
  EXPECT_NEAR(s.statics.epe(), 0.0, 1e-7);
}

TEST(EvaluatePair, MovingPointsAreBinnedByTheirObjectsMotionBeyondTheEgoMotion) {
  // A rigid scene: the sensor turns 5 degrees about z and moves 0.8 m, every static point follows it. Five
  // moving points add their own motion along y, one in each bin of kObjectMotionBinEdges.
  core::FramePair pair;
  const int statics = 40;
  const std::vector<float> own = {0.1f, 0.3f, 0.7f, 1.2f, 2.0f};
  const int n = statics + static_cast<int>(own.size());
  pair.pos1 = core::Points::Zero(n, 3);
  for (int i = 0; i < n; ++i)
    pair.pos1.row(i) << 3.f * std::cos(0.4f * i) + 0.1f * i, 2.f * std::sin(0.7f * i), 0.05f * i;
  const Eigen::Matrix3f turn = Eigen::AngleAxisf(0.0873f, Eigen::Vector3f::UnitZ()).toRotationMatrix();
  const Eigen::Vector3f t(0.8f, -0.1f, 0.f);
  pair.flow = core::Points(n, 3);
  pair.labels["moving"].assign(n, 0);
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3f p = pair.pos1.row(i).transpose();
    pair.flow->row(i) = (turn * p + t - p).transpose();
    if (i >= statics) {
      pair.flow->row(i) += Eigen::RowVector3f(0.f, own[i - statics], 0.f);
      pair.labels["moving"][i] = 1;
    }
  }
  pair.pos2 = pair.pos1 + *pair.flow;
  // The prediction misses each moving point by a known amount: 0.01·(k + 1) for bin k; static points exact.
  core::Points flow = *pair.flow;
  for (int k = 0; k < static_cast<int>(own.size()); ++k) flow(statics + k, 2) += 0.01f * (k + 1);
  const std::vector<std::uint8_t> all(n, 1), none(n, 0);
  const SceneResult s = evaluate_pair(pair, prediction(flow, all, none), {}, "turn");
  ASSERT_EQ(s.moving_by_motion.size(), kObjectMotionBinEdges.size());
  for (std::size_t k = 0; k < own.size(); ++k) {
    EXPECT_EQ(s.moving_by_motion[k].count, 1) << k;
    EXPECT_NEAR(s.moving_by_motion[k].epe(), 0.01 * (k + 1), 1e-5) << k;
  }
  // Summed over scenes per point.
  const EvalResult r = summarise({s, s});
  EXPECT_EQ(r.motion_bin_scenes, 2);
  ASSERT_EQ(r.moving_by_motion.size(), own.size());
  EXPECT_EQ(r.moving_by_motion[3].count, 2);
  EXPECT_NEAR(r.moving_by_motion[3].epe(), 0.04, 1e-5);
  EXPECT_EQ(r.to_json(false).at("moving_by_object_motion").at("bins").size(), own.size());

  // The pair's poses, where it has them, are the ego motion: a sensor said to stand still leaves every moving
  // point its whole flow (0.8 m of sensor motion and more), none of them under 0.5 m.
  core::FramePair posed = pair;
  posed.ego_motion = Eigen::Matrix4d::Identity();
  const SceneResult still = evaluate_pair(posed, prediction(flow, all, none), {}, "still");
  ASSERT_EQ(still.moving_by_motion.size(), kObjectMotionBinEdges.size());
  EXPECT_EQ(still.moving_by_motion[0].count + still.moving_by_motion[1].count, 0);
  std::int64_t binned = 0;
  for (const auto& b : still.moving_by_motion) binned += b.count;
  EXPECT_EQ(binned, static_cast<std::int64_t>(own.size()));
}

TEST(EvaluatePair, ChecksTheEgoMotionAgainstThePairsPoses) {
  core::FramePair pair = four_points();
  pair.ego_motion = Eigen::Matrix4d::Identity();
  (*pair.ego_motion)(0, 3) = 1.0;
  infer::FlowPrediction p = prediction(*pair.flow, {1, 1, 1, 1}, {0, 0, 0, 1});
  // Without an ego motion there is nothing to check.
  EXPECT_FALSE(evaluate_pair(pair, p, {}, "a").ego.has_value());
  // 0.3 m too far along x and turned by 90 degrees about z: point i (at x = i) is off by |(0.3 - i, i)|.
  registration::RigidMotion wrong;
  wrong.rotation << 0, -1, 0, 1, 0, 0, 0, 0, 1;
  wrong.translation = Eigen::Vector3f(1.3f, 0.f, 0.f);
  p.ego_motion = wrong;
  registration::RegistrationFit fit;
  fit.inlier_share = 0.4;
  fit.constraint = Eigen::Vector3d(0.3, 0.6, 0.1);
  p.ego_fit = fit;
  const SceneResult s = evaluate_pair(pair, p, {}, "a");
  ASSERT_TRUE(s.ego && s.ego->error);
  // Scored: points 0-2 (3 is ground).
  const double expected = (0.3 + std::hypot(0.7, 1.0) + std::hypot(1.7, 2.0)) / 3.0;
  EXPECT_NEAR(*s.ego->error, expected, 1e-6);
  EXPECT_TRUE(s.ego->poor);
  // Summed: one wrong and poor pair, one exact pair with a good fit.
  p.ego_motion = registration::RigidMotion::from_matrix(*pair.ego_motion);
  fit.inlier_share = 0.9;
  p.ego_fit = fit;
  const EvalResult r = summarise({s, evaluate_pair(pair, p, {}, "b")});
  EXPECT_EQ(r.ego_fit_scenes, 2);
  EXPECT_EQ(r.ego_poor, 1);
  EXPECT_NEAR(r.ego_inlier_share, 0.65, 1e-12);
  EXPECT_EQ(r.ego_error_scenes, 2);
  EXPECT_NEAR(r.ego_error, expected / 2, 1e-6);
  EXPECT_EQ(r.ego_wrong, 1);
  EXPECT_EQ(r.ego_wrong_flagged, 1);
  EXPECT_EQ(r.to_json(false)["ego_motion"]["wrong_flagged"], 1);
}

TEST(Summarise, PerPointTotalsDifferFromPerSceneMeans) {
  // Scene A: one point with error 1; scene B: three exact points.
  SceneResult a, b;
  a.all.count = 1;
  a.all.epe_sum = 1.0;
  a.all.outliers = 1;
  b.all.count = 3;
  b.all.acc_strict = b.all.acc_relaxed = 3;
  const EvalResult r = summarise({a, b});
  EXPECT_DOUBLE_EQ(r.all.per_point.epe(), 0.25);
  EXPECT_DOUBLE_EQ(r.all.scene_epe, 0.5);
  EXPECT_DOUBLE_EQ(r.all.per_point.acc_strict_rate(), 0.75);
  EXPECT_DOUBLE_EQ(r.all.scene_acc_strict, 0.5);
  EXPECT_DOUBLE_EQ(r.all.scene_outliers, 0.5);
  EXPECT_EQ(r.all.scenes, 2);
  EXPECT_EQ(r.split_scenes, 0);
}

TEST(Baselines, ZeroFlowScoresTheMagnitudeOfTheTruthAndIcpRecoversARigidScene) {
  const core::FramePair pair = four_points();
  data::GroundRemovalOptions ground;
  ground.method = data::GroundRemoval::kLabels;
  const infer::FlowPrediction zero = zero_flow_predictor(ground)(pair);
  const SceneResult z = evaluate_pair(pair, zero, {}, "z");
  EXPECT_EQ(z.all.count, 3);
  EXPECT_NEAR(z.all.epe(), 1.0, 1e-6);

  // A rigidly translated grid: ICP's flow is the truth.
  core::FramePair rigid;
  rigid.pos1.resize(400, 3);
  for (int i = 0; i < 400; ++i)
    rigid.pos1.row(i) << static_cast<float>(i % 20) * 0.5f, static_cast<float>(i / 20) * 0.5f,
        static_cast<float>((i * 7) % 5) * 0.3f;
  rigid.flow = core::Points::Zero(400, 3);
  rigid.flow->rowwise() += Eigen::RowVector3f(0.2f, -0.1f, 0.f);
  rigid.pos2 = rigid.pos1 + *rigid.flow;
  data::GroundRemovalOptions none;
  none.method = data::GroundRemoval::kNone;
  const SceneResult icp = evaluate_pair(rigid, icp_predictor(none)(rigid), {}, "icp");
  EXPECT_EQ(icp.all.count, 400);
  EXPECT_LT(icp.all.epe(), 1e-3);
  EXPECT_EQ(icp.motion, MotionSource::kEgoResidual);
  EXPECT_EQ(icp.moving.count, 0);
}

struct TempDir {
  fs::path path = fs::temp_directory_path() / ("sceneflow_eval_" + std::to_string(::getpid()));
  TempDir() { fs::create_directories(path); }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

TEST(Evaluate, ReadsADatasetFolderAndNamesFilesWithoutGroundTruth) {
  TempDir dir;
  fs::create_directories(dir.path / "split" / "seq_0000" / "ground_truth");
  io::write_kitti_sceneflow((dir.path / "split" / "seq_0000" / "ground_truth" / "000000.npz").string(), four_points());
  const auto files = list_pair_files((dir.path / "split").string());
  ASSERT_EQ(files.size(), 1u);
  data::GroundRemovalOptions ground;
  ground.method = data::GroundRemoval::kLabels;
  const EvalResult r = evaluate(files, zero_flow_predictor(ground));
  EXPECT_EQ(r.all.per_point.count, 3);
  EXPECT_EQ(r.split_scenes, 1);
  EXPECT_EQ(r.to_json()["all"]["per_point"]["points"], 3);

  core::FramePair unlabeled = four_points();
  unlabeled.flow.reset();
  const std::string path = (dir.path / "unlabeled.npz").string();
  io::write_kitti_sceneflow(path, unlabeled);
  try {
    evaluate({path}, zero_flow_predictor(ground));
    FAIL();
  } catch (const core::FileError& e) {
    EXPECT_EQ(std::string(e.what()), path + ": has no ground-truth flow to evaluate against");
  }
  try {
    list_pair_files((dir.path / "missing").string());
    FAIL();
  } catch (const core::FileError& e) {
    EXPECT_EQ(e.reason(), "no such folder");
  }
}

// A driving-like pair from first principles: 60 static points that move with the ego motion T, 10 points of
// one object that move by T·A, and 5 ground points.
core::FramePair ego_pair() {
  core::FramePair pair;
  registration::RigidMotion ego, object;
  ego.rotation = Eigen::AngleAxisf(0.05f, Eigen::Vector3f::UnitZ()).toRotationMatrix();
  ego.translation << -1.f, 0.1f, 0.f;
  object.translation << 0.8f, 0.f, 0.f;
  pair.pos1 = core::Points(75, 3);
  for (Eigen::Index i = 0; i < 75; ++i) {
    pair.pos1.row(i) << 0.3f * static_cast<float>(i % 17) - 2.f, 0.5f * static_cast<float>(i % 7), i >= 70 ? -1.7f : 0.1f * static_cast<float>(i % 5);
  }
  core::Points target = ego.apply(pair.pos1);
  target.topRows(10) = ego.apply(object.apply(pair.pos1.topRows(10)));
  pair.flow = target - pair.pos1;
  pair.pos2 = target;
  pair.labels["ground"] = std::vector<std::int32_t>(75, 0);
  pair.labels["moving"] = std::vector<std::int32_t>(75, 0);
  for (int i = 70; i < 75; ++i) pair.labels["ground"][static_cast<std::size_t>(i)] = 1;
  for (int i = 0; i < 10; ++i) pair.labels["moving"][static_cast<std::size_t>(i)] = 1;
  pair.labels2["ground"] = pair.labels["ground"];
  return pair;
}

data::GroundRemovalOptions label_ground() {
  data::GroundRemovalOptions g;
  g.method = data::GroundRemoval::kLabels;
  return g;
}

TEST(Baselines, OracleRigidIsExactOnStaticPointsAndLeavesObjectsAtTheEgoMotion) {
  const core::FramePair pair = ego_pair();
  const SceneResult r = evaluate_pair(pair, oracle_rigid_predictor(label_ground())(pair), {}, "s");
  EXPECT_EQ(r.all.count, 70);
  EXPECT_LT(r.statics.epe(), 1e-5);
  EXPECT_NEAR(r.moving.epe(), 0.8, 1e-4);  // the object's own motion is all that is missed
}

TEST(Baselines, OracleTranslationIsTheScenesMeanFlow) {
  const core::FramePair pair = ego_pair();
  const infer::FlowPrediction p = oracle_translation_predictor(label_ground())(pair);
  Eigen::RowVector3f mean = Eigen::RowVector3f::Zero();
  for (int i = 0; i < 70; ++i) mean += pair.flow->row(i);
  mean /= 70.f;
  EXPECT_LT((p.flow.row(3) - mean).norm(), 1e-5f);
  EXPECT_LT((p.flow.row(72) - mean).norm(), 1e-5f);  // ground points too (not scored)
}

TEST(Baselines, MeanFlowAveragesTheNonGroundFlowOfEveryFile) {
  const fs::path dir = fs::temp_directory_path() / ("sceneflow_eval_mean_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  core::FramePair a = four_points(), b = four_points();
  b.flow->col(0).setConstant(4.f);  // three non-ground points each: (3·1 + 3·4) / 6 = 2.5
  io::write_kitti_sceneflow((dir / "a.npz").string(), a);
  io::write_kitti_sceneflow((dir / "b.npz").string(), b);
  const Eigen::Vector3f mean = mean_flow(list_pair_files(dir.string()), label_ground());
  EXPECT_NEAR(mean.x(), 2.5f, 1e-6f);
  EXPECT_NEAR(mean.y(), 0.f, 1e-6f);
  const infer::FlowPrediction p = constant_flow_predictor(label_ground(), mean)(a);
  EXPECT_NEAR(p.flow(1, 0), 2.5f, 1e-6f);
  core::FramePair unlabeled = four_points();
  unlabeled.flow.reset();
  io::write_kitti_sceneflow((dir / "c.npz").string(), unlabeled);
  EXPECT_THROW(mean_flow(list_pair_files(dir.string()), label_ground()), core::FileError);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace sceneflow::eval
