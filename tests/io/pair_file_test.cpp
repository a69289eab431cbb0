#include "sceneflow/io/pair_file.hpp"

#include <gtest/gtest.h>

#include "io_test_support.hpp"
#include "sceneflow/io/arrays.hpp"
#include "sceneflow/io/flyingthings_npz.hpp"
#include "sceneflow/io/scene_flow_npz.hpp"

namespace sceneflow::io {
namespace {

core::FramePair pair(std::int64_t n) {
  core::FramePair p;
  p.pos1 = testing::random_points(n, 61);
  p.pos2 = testing::random_points(n + 1, 62);
  p.flow = testing::random_points(n, 63);
  return p;
}

TEST(PairFile, DetectsTheKittiLayout) {
  testing::TempDir dir;
  write_kitti_sceneflow(dir.file("k.npz"), pair(9));
  const core::FramePair back = read_pair(dir.file("k.npz"));
  EXPECT_TRUE(testing::same_points(back.pos2, pair(9).pos2));
  EXPECT_TRUE(testing::same_points(*back.flow, *pair(9).flow));
}

TEST(PairFile, DetectsTheFlyingThingsLayout) {
  testing::TempDir dir;
  core::FramePair p = pair(9);
  p.labels["valid"] = std::vector<std::int32_t>(9, 1);
  write_flyingthings(dir.file("f.npz"), p);
  const core::FramePair back = read_pair(dir.file("f.npz"));
  EXPECT_TRUE(testing::same_points(back.pos1, p.pos1));
  EXPECT_EQ(back.labels.at("valid"), p.labels.at("valid"));
}

TEST(PairFile, ReportsAMissingSecondFrameOfADetectedLayout) {
  testing::TempDir dir;
  write_npz(dir.file("h.npz"), {{"points1", array_from_points(testing::random_points(3, 1))}});
  EXPECT_FILE_ERROR(read_pair(dir.file("h.npz")), dir.file("h.npz"), "missing array 'points2'");
}

TEST(PairFile, RejectsAFileOfNeitherLayout) {
  testing::TempDir dir;
  write_npz(dir.file("x.npz"), {{"xyz", array_from_points(testing::random_points(3, 1))}});
  EXPECT_FILE_ERROR(read_pair(dir.file("x.npz")), dir.file("x.npz"),
                    "neither 'pos1'/'pos2' (KITTI layout) nor 'points1'/'points2' (FlyingThings layout)");
}

}  // namespace
}  // namespace sceneflow::io
