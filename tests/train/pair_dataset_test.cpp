#include "sceneflow/train/pair_dataset.hpp"

#include <gtest/gtest.h>

#include "sceneflow/core/error.hpp"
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
