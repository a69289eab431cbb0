#include "sceneflow/io/scene_flow_npz.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>

#include "io_test_support.hpp"
#include "sceneflow/io/arrays.hpp"

namespace sceneflow::io {
namespace {

using testing::same_points;

core::FramePair labeled_pair(std::int64_t n1, std::int64_t n2) {
  core::FramePair pair;
  pair.pos1 = testing::random_points(n1, 11);
  pair.pos2 = testing::random_points(n2, 12);
  pair.flow = testing::random_points(n1, 13, 2.0f);
  pair.labels["ground"] = testing::random_labels(n1, 14, 0, 1);
  pair.labels["object_id"] = testing::random_labels(n1, 15, -1, 40);
  pair.labels2["ground"] = testing::random_labels(n2, 16, 0, 1);
  return pair;
}

void expect_same_pair(const core::FramePair& a, const core::FramePair& b) {
  EXPECT_TRUE(same_points(a.pos1, b.pos1));
  EXPECT_TRUE(same_points(a.pos2, b.pos2));
  ASSERT_EQ(a.flow.has_value(), b.flow.has_value());
  if (a.flow) {
    EXPECT_TRUE(same_points(*a.flow, *b.flow));
  }
  ASSERT_EQ(a.color1.has_value(), b.color1.has_value());
  if (a.color1) {
    EXPECT_TRUE(same_points(*a.color1, *b.color1));
  }
  ASSERT_EQ(a.color2.has_value(), b.color2.has_value());
  if (a.color2) {
    EXPECT_TRUE(same_points(*a.color2, *b.color2));
  }
  EXPECT_EQ(a.labels, b.labels);
  EXPECT_EQ(a.labels2, b.labels2);
}

TEST(KittiSceneFlow, RoundTripsALabeledPairWithLabelsOfBothFrames) {
  testing::TempDir dir;
  core::FramePair pair = labeled_pair(100, 120);
  pair.color1 = testing::random_points(100, 17, 1.0f);
  pair.color2 = testing::random_points(120, 18, 1.0f);
  write_kitti_sceneflow(dir.file("p.npz"), pair);
  expect_same_pair(pair, read_kitti_sceneflow(dir.file("p.npz")));
}

TEST(KittiSceneFlow, WritesTheDocumentedArrays) {
  testing::TempDir dir;
  write_kitti_sceneflow(dir.file("p.npz"), labeled_pair(50, 60));
  const NpzArchive archive = read_npz(dir.file("p.npz"));
  std::vector<std::string> keys;
  for (const auto& entry : archive) keys.push_back(entry.first);
  EXPECT_EQ(keys, (std::vector<std::string>{"ground", "ground2", "gt", "object_id", "pos1", "pos2"}));
  EXPECT_EQ(archive.at("pos1").dtype, DType::kFloat32);
  EXPECT_EQ(archive.at("gt").shape, (std::vector<std::int64_t>{50, 3}));
  EXPECT_EQ(archive.at("ground").dtype, DType::kInt32);
  EXPECT_EQ(archive.at("ground2").shape, (std::vector<std::int64_t>{60}));
  EXPECT_EQ(testing::zip_methods(testing::read_bytes(dir.file("p.npz")))[0], 8);
}

TEST(KittiSceneFlow, RoundTripsAnUnlabeledPair) {
  testing::TempDir dir;
  core::FramePair pair;
  pair.pos1 = testing::random_points(40, 1);
  pair.pos2 = testing::random_points(30, 2);
  write_kitti_sceneflow(dir.file("u.npz"), pair);
  const core::FramePair back = read_kitti_sceneflow(dir.file("u.npz"));
  EXPECT_FALSE(back.flow.has_value());
  expect_same_pair(pair, back);
}

TEST(KittiSceneFlow, ReadsFloat64Files) {
  testing::TempDir dir;
  const core::Points pos1 = testing::random_points(20, 3);
  const core::Points pos2 = testing::random_points(25, 4);
  const core::Points gt = testing::random_points(20, 5);
  auto as_double = [](const core::Points& p) {
    std::vector<double> v(p.data(), p.data() + p.size());
    return NpyArray::from_vector(v, {p.rows(), 3});
  };
  write_npz(dir.file("d.npz"), {{"pos1", as_double(pos1)}, {"pos2", as_double(pos2)}, {"gt", as_double(gt)}});
  const core::FramePair pair = read_kitti_sceneflow(dir.file("d.npz"));
  EXPECT_TRUE(same_points(pair.pos1, pos1));
  EXPECT_TRUE(same_points(pair.pos2, pos2));
  EXPECT_TRUE(same_points(*pair.flow, gt));
}

TEST(KittiSceneFlow, RoutesExtraLabelArraysByNameAndLength) {
  testing::TempDir dir;
  NpzArchive archive;
  archive["pos1"] = array_from_points(testing::random_points(4, 1));
  archive["pos2"] = array_from_points(testing::random_points(3, 2));
  archive["ground2"] = NpyArray::from_vector<bool>({true, false, true}, {3});            // N2, ends in 2
  archive["class2"] = NpyArray::from_vector<std::int64_t>({5, 6, 7, 8}, {4});           // N1, ends in 2
  archive["occluded"] = NpyArray::from_vector<std::uint8_t>({0, 1, 0, 1}, {4});         // N1
  archive["intensity"] = NpyArray::from_vector<float>({0.1f, 0.2f, 0.3f, 0.4f}, {4});  // float: ignored
  write_npz(dir.file("l.npz"), archive);
  const core::FramePair pair = read_kitti_sceneflow(dir.file("l.npz"));
  EXPECT_EQ(pair.labels2.at("ground"), (std::vector<std::int32_t>{1, 0, 1}));
  EXPECT_EQ(pair.labels.at("class2"), (std::vector<std::int32_t>{5, 6, 7, 8}));
  EXPECT_EQ(pair.labels.at("occluded"), (std::vector<std::int32_t>{0, 1, 0, 1}));
  EXPECT_EQ(pair.labels.size(), 2u);
  EXPECT_EQ(pair.labels2.size(), 1u);
}

class KittiSceneFlowErrors : public ::testing::Test {
 protected:
  NpzArchive valid() const {
    NpzArchive a;
    a["pos1"] = array_from_points(testing::random_points(998, 1));
    a["pos2"] = array_from_points(testing::random_points(1000, 2));
    a["gt"] = array_from_points(testing::random_points(998, 3));
    return a;
  }
  std::string write(const NpzArchive& archive) {
    const std::string path = dir_.file("data_0001.npz");
    write_npz(path, archive);
    return path;
  }
  testing::TempDir dir_;
};

TEST_F(KittiSceneFlowErrors, WrongShape) {
  NpzArchive a = valid();
  a["pos1"] = NpyArray::from_vector<float>(std::vector<float>(10, 0.0f), {5, 2});
  const std::string path = write(a);
  EXPECT_FILE_ERROR(read_kitti_sceneflow(path), path, "array 'pos1' has shape [5,2], expected [N,3]");
}

TEST_F(KittiSceneFlowErrors, MismatchedGtLength) {
  NpzArchive a = valid();
  a["gt"] = array_from_points(testing::random_points(1000, 3));
  const std::string path = write(a);
  EXPECT_FILE_ERROR(read_kitti_sceneflow(path), path, "array 'gt' has 1000 rows but 'pos1' has 998");
}

TEST_F(KittiSceneFlowErrors, WrongDtype) {
  NpzArchive a = valid();
  a["pos2"] = NpyArray::from_vector<std::int32_t>(std::vector<std::int32_t>(9, 1), {3, 3});
  const std::string path = write(a);
  EXPECT_FILE_ERROR(read_kitti_sceneflow(path), path, "array 'pos2' has dtype int32, expected float32 or float64");
}

TEST_F(KittiSceneFlowErrors, MissingArray) {
  NpzArchive a = valid();
  a.erase("pos2");
  const std::string path = write(a);
  EXPECT_FILE_ERROR(read_kitti_sceneflow(path), path, "missing array 'pos2' (arrays in file: gt, pos1)");
}

TEST_F(KittiSceneFlowErrors, EmptyCloud) {
  NpzArchive a = valid();
  a["pos1"] = array_from_points(core::Points(0, 3));
  a["gt"] = array_from_points(core::Points(0, 3));
  const std::string path = write(a);
  EXPECT_FILE_ERROR(read_kitti_sceneflow(path), path, "array 'pos1' is empty (0 points)");
}

TEST_F(KittiSceneFlowErrors, NonFiniteCoordinate) {
  NpzArchive a = valid();
  core::Points pos2 = testing::random_points(1000, 2);
  pos2(17, 1) = std::numeric_limits<float>::infinity();
  a["pos2"] = array_from_points(pos2);
  const std::string path = write(a);
  EXPECT_FILE_ERROR(read_kitti_sceneflow(path), path, "array 'pos2' has a non-finite value at row 17");
}

TEST_F(KittiSceneFlowErrors, NonFiniteFlow) {
  NpzArchive a = valid();
  core::Points gt = testing::random_points(998, 3);
  gt(3, 0) = std::nanf("");
  a["gt"] = array_from_points(gt);
  const std::string path = write(a);
  EXPECT_FILE_ERROR(read_kitti_sceneflow(path), path, "array 'gt' has a non-finite value at row 3 (nan");
}

TEST_F(KittiSceneFlowErrors, LabelOfWrongLength) {
  NpzArchive a = valid();
  a["ground"] = NpyArray::from_vector<std::int32_t>(std::vector<std::int32_t>(997, 0), {997});
  const std::string path = write(a);
  EXPECT_FILE_ERROR(read_kitti_sceneflow(path), path, "label array 'ground' has 997 entries but 'pos1' has 998");
}

TEST_F(KittiSceneFlowErrors, LabelOutsideInt32) {
  NpzArchive a = valid();
  std::vector<std::int64_t> big(998, 0);
  big[5] = 1LL << 40;
  a["object_id"] = NpyArray::from_vector(big, {998});
  const std::string path = write(a);
  EXPECT_FILE_ERROR(read_kitti_sceneflow(path), path, "array 'object_id' has value 1099511627776 at index 5");
}

TEST_F(KittiSceneFlowErrors, GarbageBytes) {
  const std::string path = dir_.file("garbage.npz");
  testing::write_text(path, std::string(4096, '\x5a'));
  EXPECT_FILE_ERROR(read_kitti_sceneflow(path), path, "not a valid .npz (zip) archive");
}

TEST_F(KittiSceneFlowErrors, TruncatedFile) {
  const std::string path = write(valid());
  std::vector<std::uint8_t> bytes = testing::read_bytes(path);
  bytes.resize(bytes.size() - 100);
  testing::write_bytes(path, bytes);
  EXPECT_FILE_ERROR(read_kitti_sceneflow(path), path, "not a valid .npz (zip) archive");
}

TEST_F(KittiSceneFlowErrors, MissingFileAndDirectory) {
  EXPECT_FILE_ERROR(read_kitti_sceneflow(dir_.file("none.npz")), dir_.file("none.npz"), "no such file");
  EXPECT_FILE_ERROR(read_kitti_sceneflow(dir_.path()), dir_.path(), "is a directory");
}

TEST(KittiSceneFlow, DropNonFiniteKeepsPairArraysAligned) {
  testing::TempDir dir;
  core::FramePair pair = labeled_pair(10, 8);
  pair.pos1(2, 0) = std::nanf("");
  (*pair.flow)(5, 2) = -std::numeric_limits<float>::infinity();
  pair.pos2(3, 1) = std::nanf("");
  write_kitti_sceneflow(dir.file("n.npz"), pair);
  ReadOptions options;
  options.drop_non_finite = true;
  const core::FramePair back = read_kitti_sceneflow(dir.file("n.npz"), options);
  // Reference: the same rows removed by hand.
  const core::FramePair expected = core::select_points(pair, {0, 1, 3, 4, 6, 7, 8, 9}, {0, 1, 2, 4, 5, 6, 7});
  expect_same_pair(expected, back);
}

TEST(KittiSceneFlow, DropNonFiniteStillRejectsACloudWithNoFinitePoint) {
  testing::TempDir dir;
  core::FramePair pair = labeled_pair(2, 3);
  pair.pos1(0, 0) = std::nanf("");
  pair.pos1(1, 1) = std::nanf("");
  write_kitti_sceneflow(dir.file("n.npz"), pair);
  ReadOptions options;
  options.drop_non_finite = true;
  EXPECT_FILE_ERROR(read_kitti_sceneflow(dir.file("n.npz"), options), dir.file("n.npz"),
                    "array 'pos1' has no finite point");
}

TEST(KittiSceneFlow, WriterRejectsInconsistentPairs) {
  testing::TempDir dir;
  const std::string path = dir.file("w.npz");
  core::FramePair pair = labeled_pair(10, 8);
  pair.flow = testing::random_points(9, 1);
  EXPECT_FILE_ERROR(write_kitti_sceneflow(path, pair), path, "'gt' has 9 rows but 'pos1' has 10");
  pair = labeled_pair(10, 8);
  pair.labels2["ground"].pop_back();
  EXPECT_FILE_ERROR(write_kitti_sceneflow(path, pair), path, "frame-2 label 'ground' has 7 entries but 'pos2' has 8");
  pair = labeled_pair(10, 10);
  pair.labels["ground2"] = std::vector<std::int32_t>(10, 1);
  EXPECT_FILE_ERROR(write_kitti_sceneflow(path, pair), path, "already taken");
  pair = labeled_pair(10, 8);
  pair.labels["pos2"] = std::vector<std::int32_t>(10, 1);
  EXPECT_FILE_ERROR(write_kitti_sceneflow(path, pair), path, "already taken");
  pair.labels.clear();
  pair.pos1 = core::Points(0, 3);
  pair.flow.reset();
  EXPECT_FILE_ERROR(write_kitti_sceneflow(path, pair), path, "'pos1' is empty");
  EXPECT_FALSE(std::filesystem::exists(path));
}

}  // namespace
}  // namespace sceneflow::io

namespace sceneflow::io {
namespace {

Eigen::Matrix4d yawed_motion(double yaw, double x) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m(0, 0) = std::cos(yaw);
  m(0, 1) = -std::sin(yaw);
  m(1, 0) = std::sin(yaw);
  m(1, 1) = std::cos(yaw);
  m(0, 3) = x;
  return m;
}

TEST(KittiSceneFlow, RoundTripsTheEgoMotionAndTimeStepInDoublePrecision) {
  testing::TempDir dir;
  core::FramePair pair = labeled_pair(30, 40);
  pair.ego_motion = yawed_motion(0.0123456789, 1.000000123);
  pair.dt = 0.05;
  write_kitti_sceneflow(dir.file("p.npz"), pair);
  const NpzArchive archive = read_npz(dir.file("p.npz"));
  EXPECT_EQ(archive.at("ego_motion").shape, (std::vector<std::int64_t>{4, 4}));
  EXPECT_EQ(archive.at("ego_motion").dtype, DType::kFloat64);
  EXPECT_TRUE(archive.at("dt").shape.empty());
  const core::FramePair back = read_kitti_sceneflow(dir.file("p.npz"));
  ASSERT_TRUE(back.ego_motion.has_value());
  EXPECT_EQ(*back.ego_motion, *pair.ego_motion);  // bit-exact: stored as float64
  ASSERT_TRUE(back.dt.has_value());
  EXPECT_EQ(*back.dt, 0.05);
  expect_same_pair(pair, back);
}

TEST(KittiSceneFlow, RejectsAnEgoMotionThatIsNotRigid) {
  testing::TempDir dir;
  NpzArchive archive = kitti_sceneflow_to_npz(labeled_pair(5, 5), dir.file("bad.npz"));
  Eigen::Matrix<double, 4, 4, Eigen::RowMajor> scaled = 2 * Eigen::Matrix4d::Identity();
  scaled(3, 3) = 1;
  archive["ego_motion"] = NpyArray::from_vector(std::vector<double>(scaled.data(), scaled.data() + 16), {4, 4});
  write_npz(dir.file("bad.npz"), archive);
  EXPECT_THROW(read_kitti_sceneflow(dir.file("bad.npz")), core::FileError);
  archive["ego_motion"] = NpyArray::from_vector(std::vector<double>(9, 0.0), {3, 3});
  write_npz(dir.file("bad.npz"), archive);
  EXPECT_THROW(read_kitti_sceneflow(dir.file("bad.npz")), core::FileError);
  archive.erase("ego_motion");
  archive["dt"] = NpyArray::from_vector(std::vector<double>{-1.0}, {});
  write_npz(dir.file("bad.npz"), archive);
  EXPECT_THROW(read_kitti_sceneflow(dir.file("bad.npz")), core::FileError);
}

}  // namespace
}  // namespace sceneflow::io
