#include "sceneflow/io/sequence.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "io_test_support.hpp"
#include "sceneflow/io/cloud_file.hpp"

namespace sceneflow::io {
namespace {

core::PointCloud sweep(std::uint32_t seed) {
  core::PointCloud c;
  c.xyz = testing::random_points(20 + seed, seed);
  return c;
}

TEST(SweepSequence, ListsSupportedFilesSortedByName) {
  testing::TempDir dir;
  write_cloud(dir.file("0002.ply"), sweep(2));
  write_cloud(dir.file("0000.bin"), sweep(0));
  write_cloud(dir.file("0001.pcd"), sweep(1));
  write_cloud(dir.file("0003.pcd.bin"), sweep(3));
  testing::write_text(dir.file("readme.txt"), "not a sweep");
  std::filesystem::create_directories(dir.file("sub.ply"));
  const SweepSequence sequence(dir.path());
  ASSERT_EQ(sequence.size(), 4);
  EXPECT_EQ(sequence.paths(), (std::vector<std::string>{dir.file("0000.bin"), dir.file("0001.pcd"),
                                                        dir.file("0002.ply"), dir.file("0003.pcd.bin")}));
  for (std::uint32_t i = 0; i < 4; ++i) EXPECT_TRUE(testing::same_points(sequence.sweep(i).xyz, sweep(i).xyz));
}

TEST(SweepSequence, PairsConsecutiveSweepsWithAStride) {
  testing::TempDir dir;
  for (std::uint32_t i = 0; i < 5; ++i) write_cloud(dir.file("s" + std::to_string(i) + ".bin"), sweep(i));
  const SweepSequence sequence(dir.path());
  EXPECT_EQ(sequence.num_pairs(), 4);
  EXPECT_EQ(sequence.num_pairs(2), 3);
  EXPECT_EQ(sequence.num_pairs(5), 0);
  const core::FramePair pair = sequence.pair(1, 2);
  EXPECT_TRUE(testing::same_points(pair.pos1, sweep(1).xyz));
  EXPECT_TRUE(testing::same_points(pair.pos2, sweep(3).xyz));
  EXPECT_FALSE(pair.flow.has_value());
  EXPECT_THROW(sequence.num_pairs(0), core::Error);
  EXPECT_FILE_ERROR(sequence.pair(3, 2), dir.path(), "pair index 3 with stride 2 is out of range (3 pairs)");
  EXPECT_FILE_ERROR(sequence.sweep(5), dir.path(), "sweep index 5 is out of range");
}

TEST(SweepSequence, PassesReadOptionsToEverySweep) {
  testing::TempDir dir;
  core::PointCloud c = sweep(1);
  c.xyz(0, 0) = std::nanf("");
  write_cloud(dir.file("a.bin"), c);
  EXPECT_FILE_ERROR(SweepSequence(dir.path()).sweep(0), dir.file("a.bin"), "non-finite");
  ReadOptions drop;
  drop.drop_non_finite = true;
  EXPECT_EQ(SweepSequence(dir.path(), drop).sweep(0).size(), c.size() - 1);
}

TEST(SweepSequence, RejectsMissingEmptyOrNonFolderPaths) {
  testing::TempDir dir;
  EXPECT_FILE_ERROR(SweepSequence(dir.file("none")), dir.file("none"), "no such folder");
  EXPECT_FILE_ERROR(SweepSequence(dir.path()), dir.path(), "holds no sweep file (supported extensions: .bin");
  write_cloud(dir.file("a.bin"), sweep(1));
  EXPECT_FILE_ERROR(SweepSequence(dir.file("a.bin")), dir.file("a.bin"), "is not a folder");
}

}  // namespace
}  // namespace sceneflow::io
