#include "sceneflow/registration/odometry.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <cmath>
#include <random>

#include "sceneflow/core/error.hpp"

namespace sceneflow::registration {
namespace {

// A static street in world coordinates: the road, two building fronts with doors and windows set back, and
// posts, sampled densely enough that every sweep sees the same surfaces.
std::vector<Eigen::Vector3d> street(std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Eigen::Vector3d> w;
  for (int i = 0; i < 60000; ++i) w.emplace_back(-20 + 160 * u(rng), -12 + 24 * u(rng), 0.0);  // road
  for (double side : {-10.0, 10.0}) {
    for (int i = 0; i < 50000; ++i) {
      const double x = -20 + 160 * u(rng), z = 8 * u(rng);
      // Every 7 m a 1 m recess: the fronts are not smooth along x, so x is observable.
      const double depth = std::fmod(x + 40.0, 7.0) < 1.0 ? 1.0 : 0.0;
      w.emplace_back(x, side + (side > 0 ? depth : -depth), z);
    }
  }
  for (int p = 0; p < 30; ++p) {
    const double x = -15 + 5.3 * p, y = (p % 2 == 0 ? -7.5 : 7.5);
    for (int i = 0; i < 400; ++i) {
      const double a = 6.283 * u(rng);
      w.emplace_back(x + 0.15 * std::cos(a), y + 0.15 * std::sin(a), 4 * u(rng));
    }
  }
  return w;
}

Eigen::Matrix4d pose_at(int k, double speed, double yaw_rate) {
  // A sensor 1.7 m up, driving at `speed` m per sweep while turning by `yaw_rate` rad per sweep.
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  const double yaw = yaw_rate * k;
  m.topLeftCorner<3, 3>() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  m(0, 3) = speed * k;
  m(1, 3) = 0.3 * std::sin(0.2 * k);
  m(2, 3) = 1.7;
  return m;
}

core::Points sweep_from(const std::vector<Eigen::Vector3d>& world, const Eigen::Matrix4d& pose) {
  const Eigen::Matrix4d inv = pose.inverse();
  core::Points out(static_cast<Eigen::Index>(world.size()), 3);
  Eigen::Index n = 0;
  for (const Eigen::Vector3d& p : world) {
    const Eigen::Vector3d q = inv.topLeftCorner<3, 3>() * p + inv.topRightCorner<3, 1>();
    if (q.head<2>().norm() > 60.0) continue;
    out.row(n++) = q.transpose().cast<float>();
  }
  out.conservativeResize(n, 3);
  return out;
}

TEST(Odometry, FollowsADrivingSensorToCentimetres) {
  const std::vector<Eigen::Vector3d> world = street(1);
  Odometry odometry;
  const Eigen::Matrix4d first = pose_at(0, 1.2, 0.01);
  for (int k = 0; k < 12; ++k) {
    const OdometryStep step = odometry.register_sweep(sweep_from(world, pose_at(k, 1.2, 0.01)));
    const Eigen::Matrix4d truth = first.inverse() * pose_at(k, 1.2, 0.01);  // in the first sweep's frame
    EXPECT_LT((step.pose.topRightCorner<3, 1>() - truth.topRightCorner<3, 1>()).norm(), 0.03) << "sweep " << k;
    const Eigen::Matrix3d dr = step.pose.topLeftCorner<3, 3>().transpose() * truth.topLeftCorner<3, 3>();
    EXPECT_LT(Eigen::AngleAxisd(dr).angle(), 2e-3) << "sweep " << k;
  }
  EXPECT_EQ(odometry.poses().size(), 12u);
}

TEST(Odometry, LocatingASweepChangesNothingUntilItIsAccepted) {
  const std::vector<Eigen::Vector3d> world = street(2);
  Odometry whole, in_steps;
  for (int k = 0; k < 5; ++k) {
    const core::Points sweep = sweep_from(world, pose_at(k, 1.0, 0.02));
    const OdometryStep expected = whole.register_sweep(sweep);
    if (k % 2 == 0) in_steps.index_map();  // built ahead on some sweeps, in locate() on the others
    const Odometry::Located located = in_steps.locate(sweep);
    EXPECT_EQ(in_steps.poses().size(), static_cast<std::size_t>(k));
    // A second locate of the same sweep finds the same pose: the first one left the state as it was.
    EXPECT_EQ(in_steps.locate(sweep).step.pose, located.step.pose);
    const OdometryStep got = in_steps.accept(located);
    EXPECT_EQ(got.pose, expected.pose) << "sweep " << k;
    EXPECT_EQ(got.correspondences, expected.correspondences);
    EXPECT_EQ(got.sigma, expected.sigma);
  }
  EXPECT_EQ(in_steps.map_points().rows(), whole.map_points().rows());
}

TEST(Odometry, AzimuthTimesRunFromBehindThroughTheLeftToTheFront) {
  core::Points p(4, 3);
  p << -10, 0.01f, 0, 0, 10, 0, 10, 0, 0, 0, -10, 0;
  const std::vector<double> t = azimuth_times(p);
  EXPECT_NEAR(t[0], 0.0, 1e-3);
  EXPECT_NEAR(t[1], 0.25, 1e-9);
  EXPECT_NEAR(t[2], 0.5, 1e-9);
  EXPECT_NEAR(t[3], 0.75, 1e-9);
}

TEST(Odometry, DeskewUndoesTheMotionDuringASweep) {
  // A sensor moving 1 m along x per sweep sees a static point at time t from x = t; at mid-sweep it is at 0.5.
  core::Points raw(3, 3);
  std::vector<double> times = {0.0, 0.5, 0.9};
  const Eigen::Vector3d world(20, 5, 1);
  for (int i = 0; i < 3; ++i) raw.row(i) = (world - Eigen::Vector3d(times[static_cast<std::size_t>(i)], 0, 0)).transpose().cast<float>();
  Eigen::Matrix4d motion = Eigen::Matrix4d::Identity();
  motion(0, 3) = 1.0;
  const core::Points fixed = deskew(raw, times, motion);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(fixed(i, 0), 19.5, 1e-5) << i;
    EXPECT_NEAR(fixed(i, 1), 5.0, 1e-5) << i;
  }
  EXPECT_THROW(deskew(raw, {0.1}, motion), core::Error);
}

}  // namespace
}  // namespace sceneflow::registration
