#include "sceneflow/train/pair_dataset.hpp"

#include <gtest/gtest.h>

#include <algorithm>

#include "sceneflow/core/error.hpp"
#include "sceneflow/io/poses.hpp"
#include "train_fixtures.hpp"

namespace sceneflow::train {
namespace {

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const core::Error& e) {
    return e.what();
  }
  return "<no error>";
}

TEST(PairDataset, ListsPairFilesInNameOrderAndKeepsLabelsOnlyWhenAllowed) {
  const test::TempDir dir("pairs");
  test::write_pairs(dir.path() / "p", 3, 70, 1);
  const PairDataset labeled = PairDataset::open({{dir.str("p")}}, true, "data.train");
  ASSERT_EQ(labeled.size(), 3);
  EXPECT_EQ(labeled.entry(0).file, dir.str("p/000000.npz"));
  EXPECT_EQ(labeled.entry(2).file, dir.str("p/000002.npz"));
  EXPECT_TRUE(labeled.all_labeled());
  EXPECT_TRUE(labeled.read(1, false).flow.has_value());

  const PairDataset unlabeled = PairDataset::open({{dir.str("p")}}, false, "data.train");
  EXPECT_FALSE(unlabeled.any_labeled());
  const core::FramePair pair = unlabeled.read(1, false);
  EXPECT_FALSE(pair.flow.has_value());
  EXPECT_EQ(pair.labels.size(), 1u);  // only the ground mask survives
  EXPECT_EQ(pair.labels.count("ground"), 1u);

  DataSource off{dir.str("p")};
  off.labels = false;
  EXPECT_FALSE(PairDataset::open({off}, true, "data.train").any_labeled());
}

TEST(PairDataset, SequencesPairConsecutiveSweepsAndIgnoreTheirGroundTruth) {
  const test::TempDir dir("seqs");
  test::write_sequences(dir.path() / "s", 2, 4, 70, 2, /*poisoned_truth=*/true);
  const PairDataset d = PairDataset::open({{dir.str("s")}}, true, "data.train");
  ASSERT_EQ(d.size(), 6);
  EXPECT_EQ(d.entry(0).file, dir.str("s/seq_0000/sweeps/000000.pcd.bin"));
  EXPECT_EQ(d.entry(0).second, dir.str("s/seq_0000/sweeps/000001.pcd.bin"));
  EXPECT_EQ(d.entry(3).file, dir.str("s/seq_0001/sweeps/000000.pcd.bin"));
  EXPECT_EQ(d.entry(0).group, d.entry(2).group);
  EXPECT_NE(d.entry(2).group, d.entry(3).group);
  EXPECT_FALSE(d.any_labeled());
  EXPECT_FALSE(d.read(4, false).flow.has_value());

  DataSource strided{dir.str("s")};
  strided.stride = 2;
  EXPECT_EQ(PairDataset::open({strided}, false, "data.train").size(), 4);
  // A single sweep folder works as a sequence too.
  EXPECT_EQ(PairDataset::open({{dir.str("s/seq_0001/sweeps")}}, false, "data.train").size(), 3);
}

TEST(PairDataset, ASweepRangeKeepsOnlyPairsWithBothSweepsInside) {
  const test::TempDir dir("ranged");
  test::write_sequences(dir.path() / "s", 1, 8, 70, 2);
  const std::string sweeps = dir.str("s/seq_0000/sweeps");
  DataSource range{sweeps};
  range.first_sweep = 2;
  range.last_sweep = 5;
  const PairDataset d = PairDataset::open({range}, false, "data.train");
  ASSERT_EQ(d.size(), 3);  // (2,3) (3,4) (4,5)
  EXPECT_EQ(d.entry(0).file, sweeps + "/000002.pcd.bin");
  EXPECT_EQ(d.entry(2).second, sweeps + "/000005.pcd.bin");
  range.stride = 2;
  const PairDataset gap = PairDataset::open({range}, false, "data.train");
  ASSERT_EQ(gap.size(), 2);  // (2,4) (3,5)
  EXPECT_EQ(gap.entry(1).file, sweeps + "/000003.pcd.bin");
  EXPECT_EQ(gap.entry(1).second, sweeps + "/000005.pcd.bin");
  // -1 runs to the last sweep; a range past the end holds no pair and says so.
  range.stride = 1;
  range.first_sweep = 6;
  range.last_sweep = -1;
  EXPECT_EQ(PairDataset::open({range}, false, "data.train").size(), 1);  // (6,7)
  range.first_sweep = 7;
  EXPECT_EQ(error_of([&] { PairDataset::open({range}, false, "data.train"); }),
            sweeps + ": holds no pair within sweeps 7..-1 at stride 1");
  // Pair files have no sweep order to cut.
  test::write_pairs(dir.path() / "p", 2, 70, 1);
  DataSource files{dir.str("p")};
  files.first_sweep = 1;
  EXPECT_EQ(error_of([&] { PairDataset::open({files}, false, "data.train"); }).rfind("data.train[0].first_sweep:", 0),
            0u);
}

TEST(PairDataset, MissingOrEmptyFoldersAreReportedWithTheirPath) {
  const test::TempDir dir("bad");
  std::filesystem::create_directories(dir.path() / "empty");
  EXPECT_EQ(error_of([&] { PairDataset::open({{dir.str("nope")}}, false, "data.train"); }),
            dir.str("nope") + ": no such folder");
  EXPECT_EQ(error_of([&] {
              PairDataset::open({{dir.str("empty")}}, false, "data.train");
            }).rfind(dir.str("empty") + ": holds no sweeps", 0),
            0u);
  DataSource pairs{dir.str("empty")};
  pairs.kind = SourceKind::kPairs;
  EXPECT_EQ(error_of([&] { PairDataset::open({pairs}, false, "data.train"); }),
            dir.str("empty") + ": holds no .npz pair file");
}

TEST(PairDataset, HeldOutSplitKeepsSequencesWholeAndIsSeeded) {
  const test::TempDir dir("split");
  test::write_sequences(dir.path() / "s", 4, 3, 70, 3);
  const PairDataset d = PairDataset::open({{dir.str("s")}}, false, "data.train");
  const auto [train, val] = d.split(0.25, 7);
  EXPECT_EQ(train.size(), 6);
  EXPECT_EQ(val.size(), 2);
  EXPECT_EQ(val.entry(0).group, val.entry(1).group);
  for (const auto& e : train.entries()) EXPECT_NE(e.group, val.entry(0).group);
  EXPECT_EQ(d.split(0.25, 7).second.entry(0).file, val.entry(0).file);
  EXPECT_EQ(d.split(0.0, 7).second.size(), 0);
}

TEST(PairDataset, GroundRemovalByLabelsNeedsTheLabels) {
  core::FramePair pair = test::synthetic_pair(30, 10, 4);
  data::GroundRemovalOptions labels;
  labels.method = data::GroundRemoval::kLabels;
  const core::FramePair clean = remove_ground_for_training(pair, labels, "x.npz");
  EXPECT_EQ(clean.pos1.rows(), 30);
  EXPECT_EQ(clean.pos2.rows(), 30);
  pair.labels2.clear();
  EXPECT_EQ(error_of([&] { remove_ground_for_training(pair, labels, "x.npz"); }),
            "x.npz: has no ground labels for both frames, which data.ground = labels needs");
}

TEST(PairDataset, ForwardCropKeepsEachFramesViewWithItsLabels) {
  core::FramePair pair = test::synthetic_pair(30, 0, 4);
  // Frame 1: points 0-9 behind the sensor; frame 2: points 20-29 behind.
  for (Eigen::Index i = 0; i < 30; ++i) {
    pair.pos1(i, 0) = i < 10 ? -5.0f - i : 5.0f + i;
    pair.pos2(i, 0) = i >= 20 ? -5.0f - i : 5.0f + i;
    pair.pos1(i, 1) = pair.pos2(i, 1) = 0.1f * i;
  }
  const core::FramePair front = crop_for_training(pair, 90.0, "x.npz");
  ASSERT_EQ(front.pos1.rows(), 20);
  ASSERT_EQ(front.pos2.rows(), 20);
  EXPECT_FLOAT_EQ(front.pos1(0, 0), pair.pos1(10, 0));
  EXPECT_FLOAT_EQ(front.pos2(19, 0), pair.pos2(19, 0));
  ASSERT_TRUE(front.flow.has_value());
  EXPECT_EQ(front.flow->rows(), 20);
  EXPECT_FLOAT_EQ((*front.flow)(0, 2), (*pair.flow)(10, 2));
  EXPECT_EQ(crop_for_training(pair, 360.0, "x.npz").pos1.rows(), 30);
  for (Eigen::Index i = 0; i < 30; ++i) pair.pos1(i, 0) = -1.0f;
  EXPECT_EQ(error_of([&] { crop_for_training(pair, 90.0, "x.npz"); }),
            "x.npz: no points left in the forward field of view (data.crop_fov_deg)");
}

}  // namespace
}  // namespace sceneflow::train

namespace sceneflow::train {
namespace {

DataSource simulated_source(std::int64_t scenes, bool labels) {
  DataSource s;
  s.kind = SourceKind::kSimulate;
  s.preset = "kitti-like";
  s.sim_seed = 3;
  s.scenes = scenes;
  s.labels = labels;
  s.path = "simulate:kitti-like";
  // A small sensor keeps each simulated pair well under a second.
  s.sim = {{"world",
            {{"extent_ahead_m", 60}, {"extent_behind_m", 40}, {"extent_side_m", 30},
             {"populated_ahead_m", 40}, {"populated_behind_m", 20}}},
           {"sensor", {{"beams", 12}, {"azimuth_step_deg", 1.5}, {"max_range_m", 50}}}};
  return s;
}

TEST(PairDataset, SimulatedSourceMakesTheSimulatorsScenesOnDemand) {
  const PairDataset d = PairDataset::open({simulated_source(50, true)}, true, "data.train");
  ASSERT_EQ(d.size(), 50);
  EXPECT_TRUE(d.simulated(7));
  EXPECT_NE(d.describe(7).find("scene 7"), std::string::npos);
  const core::FramePair pair = d.read(7, false);
  // Exactly scene 7 of the train split of that preset and seed, as `simulate` would write it.
  sim::DatasetSpec spec = sim::DatasetSpec::defaults(sim::DatasetPreset::kKittiLike);
  spec.apply_json(simulated_source(50, true).sim);
  spec.seed = 3;
  spec.train = 50;
  const core::FramePair reference = sim::make_scene(spec, "train", 7);
  EXPECT_EQ(pair.pos1, reference.pos1);
  EXPECT_EQ(*pair.flow, *reference.flow);
  EXPECT_NE(d.read(8, false).pos1.rows(), 0);
  // Unlabeled use drops the flow as for files.
  const PairDataset u = PairDataset::open({simulated_source(50, true)}, false, "data.train");
  EXPECT_FALSE(u.read(7, false).flow.has_value());
  EXPECT_TRUE(u.read(7, false).ego_motion.has_value());  // poses are no labels
  // Held-out splits keep the simulator behind their entries.
  const auto [train, val] = d.split(0.1, 1);
  EXPECT_EQ(train.size() + val.size(), 50);
  EXPECT_NO_THROW(val.read(0, false));
}

TEST(PairDataset, PosesCompensationLeavesStaticPointsWithZeroResidual) {
  const PairDataset d = PairDataset::open({simulated_source(5, true)}, true, "data.train");
  const core::FramePair pair = d.read(1, false);
  const core::FramePair c = compensate_for_training(pair, registration::EgoMotion::kPoses, d.describe(1));
  const std::vector<std::int32_t>& moving = pair.labels.at("moving");
  float worst = 0;
  for (Eigen::Index i = 0; i < c.pos1.rows(); ++i) {
    if (moving[static_cast<std::size_t>(i)] == 0) worst = std::max(worst, c.flow->row(i).norm());
  }
  EXPECT_LT(worst, 1e-4f);
  EXPECT_GT(pair.flow->rowwise().norm().mean(), 0.2f);  // the raw flow is the ego motion's
  // ICP compensates from the points alone: the frame-2 cloud is moved by the motion ICP found, not the poses.
  const core::FramePair icp = compensate_for_training(pair, registration::EgoMotion::kIcp, d.describe(1));
  const registration::RigidMotion found = registration::icp_rigid_motion(pair.pos1, pair.pos2);
  EXPECT_LT((icp.pos2 - found.inverse().apply(pair.pos2)).cwiseAbs().maxCoeff(), 1e-4f);

  core::FramePair no_poses = pair;
  no_poses.ego_motion.reset();
  const std::string message = error_of([&] { compensate_for_training(no_poses, registration::EgoMotion::kPoses, "f.npz"); });
  EXPECT_NE(message.find("f.npz"), std::string::npos) << message;
  EXPECT_NE(message.find("data.ego_motion"), std::string::npos) << message;
}

TEST(PairDataset, SequencePairsTakeTheirEgoMotionFromPosesTxt) {
  const test::TempDir dir("seqposes");
  test::write_sequences(dir.path() / "s", 1, 3, 70, 2, false);
  std::vector<Eigen::Matrix4d> poses(3, Eigen::Matrix4d::Identity());
  for (int k = 0; k < 3; ++k) poses[static_cast<std::size_t>(k)](0, 3) = 0.5 * k;
  io::write_poses(dir.str("s/seq_0000/poses.txt"), poses);
  const PairDataset d = PairDataset::open({{dir.str("s")}}, false, "data.train");
  ASSERT_EQ(d.size(), 2);
  const core::FramePair pair = d.read(1, false);
  ASSERT_TRUE(pair.ego_motion.has_value());
  EXPECT_NEAR((*pair.ego_motion)(0, 3), -0.5, 1e-12);  // the sensor moved 0.5 m forward
  poses.pop_back();
  io::write_poses(dir.str("s/seq_0000/poses.txt"), poses);
  const std::string message = error_of([&] { PairDataset::open({{dir.str("s")}}, false, "data.train"); });
  EXPECT_NE(message.find("poses.txt"), std::string::npos) << message;
}

}  // namespace
}  // namespace sceneflow::train
