#include "sceneflow/io/raw_sweeps.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "io_test_support.hpp"

namespace sceneflow::io {
namespace {

using testing::same_points;
using testing::same_values;

core::PointCloud sweep(std::int64_t n, std::uint32_t seed) {
  core::PointCloud c;
  c.xyz = testing::random_points(n, seed);
  c.fields["intensity"] = testing::random_values(n, seed + 1, 0, 1);
  c.fields["ring"] = testing::random_channel(n, seed + 2);
  return c;
}

TEST(KittiBin, ParsesHandBuiltRecords) {
  const std::vector<float> records = {1, 2, 3, 0.5f, -4, 5, -6, 0.25f};
  const std::vector<std::uint8_t> bytes = testing::raw_bytes(records);
  const core::PointCloud c = parse_kitti_bin(bytes.data(), bytes.size(), "s.bin");
  core::Points expected(2, 3);
  expected << 1, 2, 3, -4, 5, -6;
  EXPECT_TRUE(same_points(c.xyz, expected));
  EXPECT_TRUE(same_values(c.fields.at("intensity"), {0.5f, 0.25f}));
}

TEST(KittiBin, RoundTrips) {
  testing::TempDir dir;
  core::PointCloud c = sweep(500, 1);
  c.fields.erase("ring");
  write_kitti_bin(dir.file("0001.bin"), c);
  EXPECT_EQ(testing::read_bytes(dir.file("0001.bin")).size(), 500u * 16);
  const core::PointCloud back = read_kitti_bin(dir.file("0001.bin"));
  EXPECT_TRUE(same_points(back.xyz, c.xyz));
  EXPECT_TRUE(same_values(back.fields.at("intensity"), c.fields.at("intensity")));
}

TEST(KittiBin, WritesZeroIntensityWhenAbsent) {
  testing::TempDir dir;
  core::PointCloud c;
  c.xyz = testing::random_points(3, 2);
  write_kitti_bin(dir.file("a.bin"), c);
  EXPECT_TRUE(same_values(read_kitti_bin(dir.file("a.bin")).fields.at("intensity"), {0, 0, 0}));
}

TEST(KittiBin, RejectsASizeThatIsNotWholeRecords) {
  const std::vector<std::uint8_t> bytes(16 * 3 + 5, 0);
  EXPECT_FILE_ERROR(parse_kitti_bin(bytes.data(), bytes.size(), "s.bin"), "s.bin",
                    "size 53 bytes is not a multiple of 16");
}

TEST(KittiBin, RejectsAnEmptyFile) {
  testing::TempDir dir;
  testing::write_text(dir.file("e.bin"), "");
  EXPECT_FILE_ERROR(read_kitti_bin(dir.file("e.bin")), dir.file("e.bin"), "the sweep is empty (0 points)");
}

TEST(KittiBin, RejectsNonFiniteCoordinatesUnlessDropping) {
  const std::vector<float> records = {1, 2, 3, 0.5f, NAN, 5, -6, 0.25f, 7, 8, 9, 0.75f};
  const std::vector<std::uint8_t> bytes = testing::raw_bytes(records);
  EXPECT_FILE_ERROR(parse_kitti_bin(bytes.data(), bytes.size(), "s.bin"), "s.bin",
                    "the sweep has a non-finite value at row 1 (nan, 5");
  ReadOptions drop;
  drop.drop_non_finite = true;
  const core::PointCloud c = parse_kitti_bin(bytes.data(), bytes.size(), "s.bin", drop);
  core::Points expected(2, 3);
  expected << 1, 2, 3, 7, 8, 9;
  EXPECT_TRUE(same_points(c.xyz, expected));
  EXPECT_TRUE(same_values(c.fields.at("intensity"), {0.5f, 0.75f}));
}

TEST(KittiBin, RejectsMissingFileAndDirectory) {
  testing::TempDir dir;
  EXPECT_FILE_ERROR(read_kitti_bin(dir.file("x.bin")), dir.file("x.bin"), "no such file");
  EXPECT_FILE_ERROR(read_kitti_bin(dir.path()), dir.path(), "is a directory");
}

TEST(KittiBin, WriterRejectsAFieldOfWrongLength) {
  testing::TempDir dir;
  core::PointCloud c = sweep(5, 1);
  c.fields["intensity"].pop_back();
  EXPECT_FILE_ERROR(write_kitti_bin(dir.file("a.bin"), c), dir.file("a.bin"), "field 'intensity' has 4 values");
}

TEST(NuscenesBin, ParsesHandBuiltRecords) {
  const std::vector<float> records = {1, 2, 3, 10, 31, 4, 5, 6, 20, 0};
  const std::vector<std::uint8_t> bytes = testing::raw_bytes(records);
  const core::PointCloud c = parse_nuscenes_bin(bytes.data(), bytes.size(), "s.pcd.bin");
  EXPECT_EQ(c.size(), 2);
  EXPECT_TRUE(same_values(c.fields.at("intensity"), {10, 20}));
  EXPECT_TRUE(same_values(c.fields.at("ring"), {31, 0}));
}

TEST(NuscenesBin, RoundTrips) {
  testing::TempDir dir;
  const core::PointCloud c = sweep(300, 5);
  write_nuscenes_bin(dir.file("s.pcd.bin"), c);
  const core::PointCloud back = read_nuscenes_bin(dir.file("s.pcd.bin"));
  EXPECT_TRUE(same_points(back.xyz, c.xyz));
  EXPECT_TRUE(same_values(back.fields.at("intensity"), c.fields.at("intensity")));
  EXPECT_TRUE(same_values(back.fields.at("ring"), c.fields.at("ring")));
}

TEST(NuscenesBin, RejectsASizeThatIsNotWholeRecords) {
  const std::vector<std::uint8_t> bytes(16 * 5 + 4, 0);
  EXPECT_FILE_ERROR(parse_nuscenes_bin(bytes.data(), bytes.size(), "s.pcd.bin"), "s.pcd.bin",
                    "not a multiple of 20");
}

}  // namespace
}  // namespace sceneflow::io
