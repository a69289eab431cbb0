// The readers and the challenge metrics on real sweeps (../shared/realdata, described by its README). Each test
// skips when the data is absent, and fails instead under SCENEFLOW_REQUIRE_REALDATA=1.

#include <gtest/gtest.h>
#include <zstd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>

#include "sceneflow/eval/bucketed.hpp"
#include "sceneflow/eval/evaluate.hpp"
#include "sceneflow/io/atomic_file.hpp"
#include "sceneflow/io/cloud_file.hpp"
#include "sceneflow/io/npy.hpp"
#include "sceneflow/io/pair_file.hpp"
#include "sceneflow/io/sweep_log.hpp"

namespace sceneflow {
namespace {

namespace fs = std::filesystem;

std::string realdata_dir() {
  const char* env = std::getenv("SCENEFLOW_REALDATA");
  return env != nullptr && *env != '\0' ? std::string(env) : std::string(SCENEFLOW_REALDATA_DIR);
}

bool required() {
  const char* env = std::getenv("SCENEFLOW_REQUIRE_REALDATA");
  return env != nullptr && std::string(env) == "1";
}

// The path of `entry` under the real-data folder, or "" after skipping (or failing, when required) the test.
#define REALDATA_OR_SKIP(var, entry)                                                                       \
  const std::string var = realdata_dir() + "/" + (entry);                                                  \
  if (!fs::exists(var)) {                                                                                  \
    if (required()) FAIL() << "real data missing: " << var << " (SCENEFLOW_REQUIRE_REALDATA=1)";           \
    GTEST_SKIP() << "real data absent: " << var << " (set SCENEFLOW_REALDATA to the folder of real sweeps)"; \
  }

// Runs a shell command; its exit status and what it printed (stdout and stderr).
std::pair<int, std::string> run(const std::string& command) {
  std::FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  if (pipe == nullptr) return {-1, "popen failed"};
  std::string out;
  char buffer[4096];
  while (std::fgets(buffer, sizeof buffer, pipe) != nullptr) out += buffer;
  return {pclose(pipe), out};
}

TEST(RealData, Av2ValPairReadsAsItsReadmeDescribes) {
  REALDATA_OR_SKIP(path, "av2-val-pair/pair.npz");
  const core::FramePair pair = io::read_pair(path);
  EXPECT_EQ(pair.pos1.rows(), 81346);
  EXPECT_EQ(pair.pos2.rows(), 81465);
  std::int64_t valid = 0;
  for (std::int32_t v : pair.labels.at("valid")) valid += v;
  EXPECT_EQ(valid, 63276);
  std::int64_t estimated = 0;
  const core::Points& e = pair.estimates.at("est_flow");
  for (Eigen::Index i = 0; i < e.rows(); ++i) estimated += e.row(i).allFinite() ? 1 : 0;
  EXPECT_EQ(estimated, 63276);
  ASSERT_TRUE(pair.ego_motion);
  EXPECT_TRUE(pair.ego_motion->isIdentity());
}

// ICP-Flow's own estimate, stored in the file, scored by the challenge's definition: the figures the Argoverse 2
// pair was characterised with independently of this scorer (CAR 0.082, OTHER_VEHICLES 0.084, PEDESTRIAN 0.894
// on 3 points, background static 0.0027 m).
TEST(RealData, Av2ValPairStoredEstimateScoresAsPublished) {
  REALDATA_OR_SKIP(path, "av2-val-pair/pair.npz");
  const core::FramePair pair = io::read_pair(path);
  data::GroundRemovalOptions ground;
  ground.method = data::GroundRemoval::kLabels;
  const infer::FlowPrediction p = eval::stored_flow_predictor(ground, "est_flow")(pair);
  const eval::SceneResult scene = eval::evaluate_pair(pair, p, eval::EvalOptions{}, "pair.npz");
  ASSERT_TRUE(scene.bucketed);
  const eval::BucketedSums& b = *scene.bucketed;
  EXPECT_NEAR(b.dynamic_normalized(eval::MetaClass::kCar), 0.082, 5e-4);
  EXPECT_NEAR(b.dynamic_normalized(eval::MetaClass::kOtherVehicles), 0.084, 5e-4);
  EXPECT_NEAR(b.dynamic_normalized(eval::MetaClass::kPedestrian), 0.894, 5e-4);
  EXPECT_NEAR(b.static_epe(eval::MetaClass::kBackground), 0.0027, 5e-5);
  ASSERT_TRUE(scene.three_way);
  EXPECT_NEAR(scene.three_way->full.epe(), 0.048, 5e-4);
}

TEST(RealData, KittiRawSweepsReadCompressed) {
  REALDATA_OR_SKIP(dir, "kitti-raw-2011_09_26_drive_0005");
  const io::SweepLog log(dir, io::LogFormat::kSweeps);
  ASSERT_EQ(log.size(), 154);
  EXPECT_EQ(log.sweeps().front().name, "0000000000");
  // The reference count: the zstd frame's own content size over KITTI's 16-byte records, read from the raw bytes.
  const std::string file = dir + "/0000000000.bin.zst";
  std::vector<char> packed(fs::file_size(file));
  std::FILE* f = std::fopen(file.c_str(), "rb");
  ASSERT_NE(f, nullptr);
  ASSERT_EQ(std::fread(packed.data(), 1, packed.size(), f), packed.size());
  std::fclose(f);
  const unsigned long long plain = ZSTD_getFrameContentSize(packed.data(), packed.size());
  ASSERT_NE(plain, ZSTD_CONTENTSIZE_ERROR);
  ASSERT_NE(plain, ZSTD_CONTENTSIZE_UNKNOWN);
  const core::PointCloud sweep = log.sweep(0);
  EXPECT_EQ(static_cast<unsigned long long>(sweep.size()) * 16, plain);
  EXPECT_GT(sweep.size(), 100000);
  EXPECT_TRUE(sweep.xyz.allFinite());
  EXPECT_EQ(sweep.fields.count("intensity"), 1u);
}

TEST(RealData, Av2SweepsReadAsNpy) {
  REALDATA_OR_SKIP(path, "av2-sweeps/sweep0.npy");
  const core::PointCloud c = io::read_cloud(path);
  EXPECT_EQ(c.size() * 16 + 128, static_cast<std::int64_t>(fs::file_size(path)));  // [N,4] float32 after a header
  EXPECT_EQ(c.fields.count("column_3"), 1u);
}

// The CLI scores the pair file as it is, with the challenge's metric beside the three-way EPE.
TEST(RealData, EvalScoresTheAv2PairWithBothChallengeMetrics) {
  REALDATA_OR_SKIP(dir, "av2-val-pair");
  const auto [status, out] = run(std::string(SCENEFLOW_CLI_PATH) + " eval " + dir +
                                  " --ground labels --baseline zero --baseline stored");
  ASSERT_EQ(status, 0) << out;
  EXPECT_NE(out.find("bucketed normalized EPE"), std::string::npos) << out;
  EXPECT_NE(out.find("stored estimate (est_flow)"), std::string::npos) << out;
  // Zero flow on an ego-compensated pair moves nothing: exactly 1 on every dynamic class.
  const std::size_t zero = out.find("zero flow", out.find("bucketed normalized EPE"));
  ASSERT_NE(zero, std::string::npos) << out;
  EXPECT_NE(out.substr(zero, out.find('\n', zero) - zero).find("1.0000"), std::string::npos) << out.substr(zero, 200);
}

// An unlabeled real drive gets the label-free measures, and ICP lands frame 1 nearer frame 2 than zero flow does.
TEST(RealData, EvalMeasuresAnUnlabeledKittiDriveWithoutLabels) {
  REALDATA_OR_SKIP(dir, "kitti-raw-2011_09_26_drive_0005");
  const std::string json = ::testing::TempDir() + "/sceneflow_realdata_kitti.json";
  const auto [status, out] = run(std::string(SCENEFLOW_CLI_PATH) + " eval " + dir +
                                  " --format sweeps --baseline zero --baseline icp --icp-voxel 0.3 --limit 2 "
                                  "--stride 50 --cycle --json " + json);
  ASSERT_EQ(status, 0) << out;
  EXPECT_NE(out.find("label-free measures only"), std::string::npos) << out;
  const std::vector<std::uint8_t> bytes = io::read_file_bytes(json);
  const nlohmann::json j = nlohmann::json::parse(bytes.begin(), bytes.end());
  ASSERT_EQ(j.at("methods").size(), 2u);
  const double zero = j["methods"][0]["label_free"]["next_sweep_m"].get<double>();
  const double icp = j["methods"][1]["label_free"]["next_sweep_m"].get<double>();
  EXPECT_LT(icp, 0.75 * zero) << out;
  EXPECT_EQ(j["methods"][0]["label_free"]["cycle_m"].get<double>(), 0.0);  // zero flow is consistent, and wrong
}

// infer with the sequence odometry on the 22-sweep drive, which its README describes as a straight road at about
// 0.8 m a sweep: every pair gets a flow, and the static world moves towards the sensor by about that much.
TEST(RealData, InferWithOdometryFollowsTheStraightDrive) {
  REALDATA_OR_SKIP(dir, "kitti-raw-22-sweeps");
  const std::string out = ::testing::TempDir() + "/sceneflow_realdata_odometry";
  fs::remove_all(out);
  const auto [status, log] = run(std::string(SCENEFLOW_CLI_PATH) + " infer " + dir +
                                  " --format sweeps --ground ransac --ego-motion odometry -o " + out);
  ASSERT_EQ(status, 0) << log;
  EXPECT_NE(log.find("odometry: 22 sweeps"), std::string::npos) << log;
  std::vector<double> forward;
  for (int i = 0; i < 21; ++i) {
    const std::string name = std::string(10 - std::to_string(i).size(), '0') + std::to_string(i);
    const io::NpyArray flow = io::read_npy(out + "/" + name + ".npy");
    ASSERT_EQ(flow.shape.size(), 2u) << name;
    const std::vector<float> v = flow.to_float32();
    std::vector<float> x;
    for (std::size_t k = 0; k < v.size(); k += 3) x.push_back(v[k]);
    std::nth_element(x.begin(), x.begin() + static_cast<std::ptrdiff_t>(x.size() / 2), x.end());
    forward.push_back(-x[x.size() / 2]);
  }
  for (double f : forward) {
    EXPECT_GT(f, 0.6);
    EXPECT_LT(f, 1.0);
  }
}

}  // namespace
}  // namespace sceneflow
