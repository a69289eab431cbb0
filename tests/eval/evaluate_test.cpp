#include "sceneflow/eval/evaluate.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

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

}  // namespace
}  // namespace sceneflow::eval
