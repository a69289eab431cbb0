#include "sceneflow/io/poses.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <fstream>

#include "io_test_support.hpp"
#include "sceneflow/core/error.hpp"

namespace sceneflow::io {
namespace {

Eigen::Matrix4d pose(double yaw, const Eigen::Vector3d& t) {
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  p.translation() = t;
  return p.matrix();
}

TEST(Poses, RoundTripBitExact) {
  testing::TempDir dir;
  const std::vector<Eigen::Matrix4d> poses = {pose(0.1, {1, 2, 3}), pose(-2.9, {1e5 / 3.0, -7.25, 0.1})};
  write_poses(dir.file("poses.txt"), poses);
  const std::vector<Eigen::Matrix4d> back = read_poses(dir.file("poses.txt"));
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[0], poses[0]);
  EXPECT_EQ(back[1], poses[1]);
}

TEST(Poses, RelativeMotionMapsSensorIToSensorJ) {
  const Eigen::Matrix4d a = pose(0.2, {10, 5, 1}), b = pose(0.25, {11, 5.5, 1});
  const Eigen::Vector4d world(20, -3, 0.5, 1);
  const Eigen::Vector4d in_a = a.inverse() * world, in_b = b.inverse() * world;
  EXPECT_LT((relative_motion(a, b) * in_a - in_b).norm(), 1e-12);
}

TEST(Poses, RejectsMalformedLinesNamingTheLine) {
  testing::TempDir dir;
  std::ofstream(dir.file("short.txt")) << "1 0 0 0 0 1 0 0 0 0 1 0\n1 0 0 0 0 1 0 0 0 0 1\n";
  try {
    read_poses(dir.file("short.txt"));
    FAIL() << "no error";
  } catch (const core::FileError& e) {
    EXPECT_NE(std::string(e.what()).find("line 2"), std::string::npos) << e.what();
  }
  std::ofstream(dir.file("nan.txt")) << "1 0 0 nan 0 1 0 0 0 0 1 0\n";
  EXPECT_THROW(read_poses(dir.file("nan.txt")), core::FileError);
  std::ofstream(dir.file("scaled.txt")) << "2 0 0 0 0 2 0 0 0 0 2 0\n";
  EXPECT_THROW(read_poses(dir.file("scaled.txt")), core::FileError);
  EXPECT_THROW(read_poses(dir.file("missing.txt")), core::FileError);
}

}  // namespace
}  // namespace sceneflow::io
