#include "sceneflow/sim/dataset.hpp"

#include <ATen/Parallel.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <unistd.h>

#include "sceneflow/core/error.hpp"
#include "sceneflow/io/flyingthings_npz.hpp"
#include "sceneflow/io/poses.hpp"
#include "sceneflow/io/raw_sweeps.hpp"
#include "sceneflow/io/scene_flow_npz.hpp"
#include "sceneflow/io/sequence.hpp"
#include "sceneflow/sim/statistics.hpp"

namespace sceneflow::sim {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// Small sensors and worlds so that each test stays well under a second.
const json kSmallDriving = {
    {"world",
     {{"extent_ahead_m", 60}, {"extent_behind_m", 40}, {"extent_side_m", 30},
      {"populated_ahead_m", 40}, {"populated_behind_m", 20}}},
    {"sensor", {{"beams", 12}, {"azimuth_step_deg", 1.5}, {"max_range_m", 50}}}};

DatasetSpec small_spec(DatasetPreset preset, std::int64_t train, std::int64_t eval) {
  DatasetSpec s = DatasetSpec::defaults(preset);
  if (preset == DatasetPreset::kFlying) {
    s.apply_json(json{{"flying", {{"points", 512}, {"objects", json::array({2, 4})}}}});
  } else {
    s.apply_json(kSmallDriving);
  }
  s.train = train;
  s.eval = eval;
  s.sweeps = 3;
  s.test = 0;
  s.seed = 11;
  return s;
}

class TempDir {
 public:
  TempDir() {
    static int counter = 0;
    path_ = fs::temp_directory_path() /
            ("sceneflow_sim_test_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
    fs::remove_all(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

std::string fmt_index(std::int64_t k) {
  char name[32];
  std::snprintf(name, sizeof name, "%06lld.npz", static_cast<long long>(k));
  return name;
}

std::vector<char> bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

TEST(Dataset, KittiLikeSceneIsCroppedToTheCameraView) {
  const core::FramePair p = make_scene(small_spec(DatasetPreset::kKittiLike, 2, 1), "train", 0);
  ASSERT_GT(p.pos1.rows(), 100);
  for (const core::Points* cloud : {&p.pos1, &p.pos2}) {
    for (Eigen::Index i = 0; i < cloud->rows(); ++i) {
      EXPECT_LE(std::abs(std::atan2((*cloud)(i, 1), (*cloud)(i, 0))), M_PI / 4 + 1e-5);
    }
  }
  for (const char* name : {"ground", "object_id", "class", "occluded", "moving"}) {
    EXPECT_EQ(p.labels.at(name).size(), static_cast<std::size_t>(p.pos1.rows())) << name;
  }
  // Points whose position at t+dt leaves the view are flagged.
  for (Eigen::Index i = 0; i < p.pos1.rows(); ++i) {
    const Eigen::Vector3f q = p.pos1.row(i) + p.flow->row(i);
    if (std::abs(std::atan2(q.y(), q.x())) > M_PI / 4 + 1e-5) {
      EXPECT_EQ(p.labels.at("occluded")[static_cast<std::size_t>(i)], 1);
    }
  }
}

TEST(Dataset, SceneDependsOnlyOnSeedSplitAndIndex) {
  const DatasetSpec spec = small_spec(DatasetPreset::kKittiLike, 3, 2);
  DatasetSpec bigger = spec;
  bigger.train = 50;
  EXPECT_EQ(make_scene(spec, "train", 1).pos1, make_scene(bigger, "train", 1).pos1);
  EXPECT_NE(make_scene(spec, "train", 1).pos1, make_scene(spec, "train", 0).pos1);
  EXPECT_NE(make_scene(spec, "test", 1).pos1, make_scene(spec, "train", 1).pos1);
  DatasetSpec reseeded = spec;
  reseeded.seed = 12;
  EXPECT_NE(make_scene(reseeded, "train", 1).pos1, make_scene(spec, "train", 1).pos1);
  EXPECT_THROW(make_scene(spec, "val", 0), core::ConfigError);
  EXPECT_THROW(make_scene(spec, "train", 3), core::ConfigError);
}

TEST(Dataset, KittiLikeFilesReadBackAsTheInMemoryScenes) {
  TempDir dir;
  const DatasetSpec spec = small_spec(DatasetPreset::kKittiLike, 2, 1);
  std::vector<std::int64_t> seen;
  const json manifest = write_dataset(spec, dir.path().string(), [&](std::int64_t d, std::int64_t) { seen.push_back(d); });
  ASSERT_TRUE(fs::exists(dir.path() / "manifest.json"));
  EXPECT_EQ(seen.back(), 3);
  EXPECT_EQ(manifest.at("splits").at("train").at("scenes"), 2);
  EXPECT_EQ(manifest.at("splits").at("test").at("scenes"), 1);
  EXPECT_EQ(manifest.at("seed"), 11);
  for (const auto& [split, index] : {std::pair<std::string, int>{"train", 0}, {"train", 1}, {"test", 0}}) {
    const core::FramePair disk = io::read_kitti_sceneflow((dir.path() / split / (index == 0 ? "000000.npz" : "000001.npz")).string());
    const core::FramePair mem = make_scene(spec, split, index);
    EXPECT_EQ(disk.pos1, mem.pos1);
    EXPECT_EQ(disk.pos2, mem.pos2);
    EXPECT_EQ(*disk.flow, *mem.flow);
    EXPECT_EQ(disk.labels, mem.labels);
    EXPECT_EQ(disk.labels2, mem.labels2);
  }
  const json on_disk = json::parse(bytes(dir.path() / "manifest.json"));
  EXPECT_EQ(on_disk, manifest);
  EXPECT_EQ(on_disk.at("config").at("sensor").at("beams"), 12);
}

TEST(Dataset, SameSeedGivesByteIdenticalFilesWhateverTheThreadCount) {
  TempDir a, b;
  const DatasetSpec spec = small_spec(DatasetPreset::kKittiLike, 3, 1);
  const int threads = at::get_num_threads();
  at::set_num_threads(1);
  write_dataset(spec, a.path().string());
  at::set_num_threads(2);
  write_dataset(spec, b.path().string());
  at::set_num_threads(threads);
  int files = 0;
  for (const auto& entry : fs::recursive_directory_iterator(a.path())) {
    if (!entry.is_regular_file()) continue;
    const fs::path rel = fs::relative(entry.path(), a.path());
    EXPECT_EQ(bytes(entry.path()), bytes(b.path() / rel)) << rel;
    ++files;
  }
  EXPECT_EQ(files, 5);  // 4 scenes + manifest
}

TEST(Dataset, NuscenesLikeSequencesAreOrderedSweepsWithSeparateGroundTruth) {
  TempDir dir;
  const DatasetSpec spec = small_spec(DatasetPreset::kNuscenesLike, 1, 1);
  write_dataset(spec, dir.path().string());
  const fs::path seq = dir.path() / "train" / "seq_0000";
  const io::SweepSequence sweeps((seq / "sweeps").string());
  ASSERT_EQ(sweeps.size(), 3);
  EXPECT_TRUE(fs::exists(dir.path() / "val" / "seq_0000" / "sweeps" / "000002.pcd.bin"));
  const SimulatedSequence mem = make_sequence(spec, "train", 0);
  for (std::int64_t k = 0; k + 1 < 3; ++k) {
    const core::FramePair gt = io::read_kitti_sceneflow((seq / "ground_truth" / fmt_index(k)).string());
    // The labeled pair is exactly (sweep k, sweep k+1).
    EXPECT_EQ(gt.pos1, sweeps.sweep(k).xyz);
    EXPECT_EQ(gt.pos2, sweeps.sweep(k + 1).xyz);
    EXPECT_EQ(*gt.flow, *mem.pairs[static_cast<std::size_t>(k)].flow);
  }
  const core::PointCloud s0 = io::read_nuscenes_bin((seq / "sweeps" / "000000.pcd.bin").string());
  EXPECT_EQ(s0.fields.at("ring"), mem.sweeps[0].fields.at("ring"));
  EXPECT_EQ(s0.fields.at("intensity"), mem.sweeps[0].fields.at("intensity"));
  EXPECT_FALSE(fs::exists(seq / "ground_truth" / "000002.npz"));
}

TEST(Dataset, NuscenesLikeSceneIsTheFirstPairOfItsSequence) {
  const DatasetSpec spec = small_spec(DatasetPreset::kNuscenesLike, 2, 1);
  const core::FramePair scene = make_scene(spec, "train", 1);
  const SimulatedSequence seq = make_sequence(spec, "train", 1);
  ASSERT_EQ(seq.pairs.size(), 2u);
  EXPECT_EQ(scene.pos1, seq.pairs[0].pos1);
  EXPECT_EQ(scene.pos2, seq.pairs[0].pos2);
  EXPECT_EQ(*scene.flow, *seq.pairs[0].flow);
  EXPECT_EQ(seq.pairs[1].pos1, seq.pairs[0].pos2);  // consecutive pairs share a sweep
}

// The static points of a pair move exactly with its stored ego motion: T·p − p (T from the sensor poses) is
// the simulator's own per-object flow wherever the object does not move.
void expect_static_flow_is_ego_flow(const core::FramePair& pair) {
  ASSERT_TRUE(pair.ego_motion.has_value());
  const Eigen::Matrix4d t = *pair.ego_motion;
  const std::vector<std::int32_t>& moving = pair.labels.at("moving");
  std::int64_t checked = 0;
  for (Eigen::Index i = 0; i < pair.pos1.rows(); ++i) {
    if (moving[static_cast<std::size_t>(i)] != 0) continue;
    const Eigen::Vector3d p = pair.pos1.row(i).transpose().cast<double>();
    const Eigen::Vector3d ego = t.topLeftCorner<3, 3>() * p + t.topRightCorner<3, 1>() - p;
    ASSERT_LT((ego - pair.flow->row(i).transpose().cast<double>()).norm(), 1e-4) << "point " << i;
    ++checked;
  }
  EXPECT_GT(checked, 100);
}

TEST(Dataset, KittiLikePairsCarryTheirEgoMotionAndTimeStep) {
  const DatasetSpec spec = small_spec(DatasetPreset::kKittiLike, 2, 1);
  const core::FramePair pair = make_scene(spec, "train", 0);
  expect_static_flow_is_ego_flow(pair);
  ASSERT_TRUE(pair.dt.has_value());
  EXPECT_DOUBLE_EQ(*pair.dt, spec.dt);
  // The ego vehicle drives forward: frame-1 points move backwards in frame 2.
  EXPECT_LT((*pair.ego_motion)(0, 3), 0.0);
}

TEST(Dataset, NuscenesLikeTestSplitAndPosesFileMatchTheGroundTruth) {
  TempDir dir;
  DatasetSpec spec = small_spec(DatasetPreset::kNuscenesLike, 1, 1);
  spec.test = 1;
  EXPECT_EQ(spec.splits(), (std::vector<std::string>{"train", "val", "test"}));
  write_dataset(spec, dir.path().string());
  const fs::path seq = dir.path() / "test" / "seq_0000";
  const std::vector<Eigen::Matrix4d> poses = io::read_poses((seq / "poses.txt").string());
  ASSERT_EQ(poses.size(), 3u);
  for (std::int64_t k = 0; k + 1 < 3; ++k) {
    const core::FramePair gt = io::read_kitti_sceneflow((seq / "ground_truth" / fmt_index(k)).string());
    ASSERT_TRUE(gt.ego_motion.has_value());
    EXPECT_LT((io::relative_motion(poses[static_cast<std::size_t>(k)], poses[static_cast<std::size_t>(k + 1)]) -
               *gt.ego_motion).cwiseAbs().maxCoeff(), 1e-9);
    expect_static_flow_is_ego_flow(gt);
  }
  // Test sequences are other scenes than the validation ones.
  EXPECT_NE(make_scene(spec, "test", 0).pos1, make_scene(spec, "val", 0).pos1);
}

TEST(Dataset, OutputPathThatIsAFileIsAFileError) {
  TempDir dir;
  fs::create_directories(dir.path());
  const fs::path file = dir.path() / "occupied";
  std::ofstream(file) << "x";
  try {
    write_dataset(small_spec(DatasetPreset::kKittiLike, 1, 0), file.string());
    FAIL() << "expected core::FileError";
  } catch (const core::FileError& e) {
    EXPECT_EQ(e.path(), file.string());
  }
}

TEST(Dataset, FlyingFilesReadBackWithValidMask) {
  TempDir dir;
  const DatasetSpec spec = small_spec(DatasetPreset::kFlying, 1, 1);
  write_dataset(spec, dir.path().string());
  const core::FramePair disk = io::read_flyingthings((dir.path() / "val" / "000000.npz").string());
  const core::FramePair mem = make_scene(spec, "val", 0);
  EXPECT_EQ(disk.pos1, mem.pos1);
  EXPECT_EQ(*disk.flow, *mem.flow);
  EXPECT_EQ(disk.labels.at("valid"), mem.labels.at("valid"));
  EXPECT_EQ(*disk.color1, *mem.color1);
}

TEST(Dataset, BadSpecFailsBeforeAnythingIsWritten) {
  TempDir dir;
  DatasetSpec spec = small_spec(DatasetPreset::kKittiLike, 1, 1);
  spec.sensor.beams = 0;
  spec.sensor.elevations_deg.clear();
  EXPECT_THROW(write_dataset(spec, dir.path().string()), core::ConfigError);
  EXPECT_FALSE(fs::exists(dir.path()));
  spec = small_spec(DatasetPreset::kKittiLike, -1, 1);
  EXPECT_THROW(write_dataset(spec, dir.path().string()), core::ConfigError);
  EXPECT_FALSE(fs::exists(dir.path()));
}

TEST(Dataset, StatisticsOfTheWrittenDatasetMatchTheManifest) {
  TempDir dir;
  const json manifest = write_dataset(small_spec(DatasetPreset::kKittiLike, 2, 1), dir.path().string());
  const SummaryStatistics s = dataset_statistics(dir.path().string());
  EXPECT_EQ(s.pairs, 3);
  EXPECT_EQ(s.to_json(), manifest.at("statistics"));
  EXPECT_GT(s.mean_nonground_points, 0);
  EXPECT_THROW(dataset_statistics((dir.path() / "missing").string()), core::FileError);
}

}  // namespace
}  // namespace sceneflow::sim
