#include "sceneflow/io/flyingthings_npz.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "io_test_support.hpp"
#include "sceneflow/io/arrays.hpp"

namespace sceneflow::io {
namespace {

using testing::same_points;

core::FramePair ft_pair() {
  core::FramePair pair;
  pair.pos1 = testing::random_points(64, 21);
  pair.pos2 = testing::random_points(64, 22);
  pair.color1 = testing::random_points(64, 23, 1.0f);
  pair.color2 = testing::random_points(64, 24, 1.0f);
  pair.flow = testing::random_points(64, 25, 1.0f);
  pair.labels["valid"] = testing::random_labels(64, 26, 0, 1);
  return pair;
}

TEST(FlyingThings, RoundTripsAPair) {
  testing::TempDir dir;
  const core::FramePair pair = ft_pair();
  write_flyingthings(dir.file("ft.npz"), pair);
  const core::FramePair back = read_flyingthings(dir.file("ft.npz"));
  EXPECT_TRUE(same_points(back.pos1, pair.pos1));
  EXPECT_TRUE(same_points(back.pos2, pair.pos2));
  EXPECT_TRUE(same_points(*back.color1, *pair.color1));
  EXPECT_TRUE(same_points(*back.color2, *pair.color2));
  EXPECT_TRUE(same_points(*back.flow, *pair.flow));
  EXPECT_EQ(back.labels, pair.labels);
}

TEST(FlyingThings, WritesFlowNet3DArrayNamesAndABoolMask) {
  testing::TempDir dir;
  write_flyingthings(dir.file("ft.npz"), ft_pair());
  const NpzArchive archive = read_npz(dir.file("ft.npz"));
  std::vector<std::string> keys;
  for (const auto& entry : archive) keys.push_back(entry.first);
  EXPECT_EQ(keys, (std::vector<std::string>{"color1", "color2", "flow", "points1", "points2", "valid_mask1"}));
  EXPECT_EQ(archive.at("valid_mask1").dtype, DType::kBool);
  EXPECT_EQ(archive.at("valid_mask1").shape, (std::vector<std::int64_t>{64}));
}

TEST(FlyingThings, ReadsAMaskOfAnotherIntegerDtype) {
  testing::TempDir dir;
  NpzArchive archive;
  archive["points1"] = array_from_points(testing::random_points(3, 1));
  archive["points2"] = array_from_points(testing::random_points(3, 2));
  archive["valid_mask1"] = NpyArray::from_vector<std::uint8_t>({1, 0, 1}, {3});
  write_npz(dir.file("m.npz"), archive);
  EXPECT_EQ(read_flyingthings(dir.file("m.npz")).labels.at("valid"), (std::vector<std::int32_t>{1, 0, 1}));
}

TEST(FlyingThings, RejectsMissingPoints2) {
  testing::TempDir dir;
  NpzArchive archive;
  archive["points1"] = array_from_points(testing::random_points(3, 1));
  write_npz(dir.file("m.npz"), archive);
  EXPECT_FILE_ERROR(read_flyingthings(dir.file("m.npz")), dir.file("m.npz"), "missing array 'points2'");
}

TEST(FlyingThings, RejectsAMaskOfWrongLength) {
  testing::TempDir dir;
  NpzArchive archive;
  archive["points1"] = array_from_points(testing::random_points(3, 1));
  archive["points2"] = array_from_points(testing::random_points(3, 2));
  archive["valid_mask1"] = NpyArray::from_vector<bool>({true, false}, {2});
  write_npz(dir.file("m.npz"), archive);
  EXPECT_FILE_ERROR(read_flyingthings(dir.file("m.npz")), dir.file("m.npz"),
                    "array 'valid_mask1' has 2 entries but 'points1' has 3");
}

TEST(FlyingThings, RejectsColourOfWrongLength) {
  testing::TempDir dir;
  NpzArchive archive;
  archive["points1"] = array_from_points(testing::random_points(3, 1));
  archive["points2"] = array_from_points(testing::random_points(4, 2));
  archive["color2"] = array_from_points(testing::random_points(3, 3));
  write_npz(dir.file("m.npz"), archive);
  EXPECT_FILE_ERROR(read_flyingthings(dir.file("m.npz")), dir.file("m.npz"),
                    "array 'color2' has 3 rows but 'points2' has 4");
}

TEST(FlyingThings, RejectsAnExtraArrayNamedLikeTheMaskLabel) {
  testing::TempDir dir;
  NpzArchive archive;
  archive["points1"] = array_from_points(testing::random_points(2, 1));
  archive["points2"] = array_from_points(testing::random_points(2, 2));
  archive["valid_mask1"] = NpyArray::from_vector<bool>({true, false}, {2});
  archive["valid"] = NpyArray::from_vector<std::int32_t>({1, 1}, {2});
  write_npz(dir.file("m.npz"), archive);
  EXPECT_FILE_ERROR(read_flyingthings(dir.file("m.npz")), dir.file("m.npz"),
                    "array 'valid' collides with the label read from 'valid_mask1'");
}

TEST(FlyingThings, DropNonFiniteDropsFrameOnePointsWithBadColour) {
  testing::TempDir dir;
  core::FramePair pair = ft_pair();
  (*pair.color1)(10, 0) = std::nanf("");
  write_flyingthings(dir.file("ft.npz"), pair);
  EXPECT_FILE_ERROR(read_flyingthings(dir.file("ft.npz")), dir.file("ft.npz"), "array 'color1' has a non-finite");
  ReadOptions options;
  options.drop_non_finite = true;
  const core::FramePair back = read_flyingthings(dir.file("ft.npz"), options);
  EXPECT_EQ(back.pos1.rows(), 63);
  EXPECT_EQ(back.labels.at("valid").size(), 63u);
  EXPECT_EQ(back.pos2.rows(), 64);
}

}  // namespace
}  // namespace sceneflow::io
