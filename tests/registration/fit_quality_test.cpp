#include "sceneflow/registration/fit_quality.hpp"

#include <gtest/gtest.h>
#include <omp.h>

#include <random>

#include "sceneflow/registration/icp.hpp"
#include "street_fixture.hpp"

namespace sceneflow::registration {
namespace {

RigidMotion moved_by(float x, float y) {
  RigidMotion m;
  m.translation = Eigen::Vector3f(x, y, 0.f);
  return m;
}

TEST(FitQuality, TheRightMotionPutsTheSweepOnTheOther) {
  const RigidMotion truth = moved_by(-1.f, 0.2f);
  const core::Points source = test::street_sweep(RigidMotion(), 1);
  const PointIndex target(test::street_sweep(truth, 2));
  const RegistrationFit fit = registration_fit(source, target, truth);
  // Only the points that leave the 40 m window and the thin poles' sparse sampling miss.
  EXPECT_GT(fit.inlier_share, 0.9);
  EXPECT_LT(fit.rmse, 0.15);
  EXPECT_FALSE(is_poor(fit));
  // Walls (normal y) dominate; pole and box ends constrain x.
  EXPECT_GT(fit.constraint.y(), fit.constraint.x());
  EXPECT_GT(fit.constraint.x(), 0.1);
  EXPECT_NEAR(fit.constraint.sum(), 1.0, 1e-6);
}

TEST(FitQuality, IsTheSameWithIcpsNormalsOnAnyNumberOfThreads) {
  const RigidMotion truth = moved_by(-1.f, 0.2f);
  const core::Points source = test::street_sweep(RigidMotion(), 1);
  const PointIndex target(test::street_sweep(truth, 2));
  IcpOptions icp;
  SurfaceNormals normals(target, icp.normal_neighbours);
  const RigidMotion shared = icp_rigid_motion(source, target, icp, RigidMotion(), &normals);
  const RigidMotion own = icp_rigid_motion(source, target, icp, RigidMotion());
  EXPECT_EQ(shared.matrix(), own.matrix());
  const RegistrationFit with = registration_fit(source, target, shared, {}, &normals);
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  const RegistrationFit alone = registration_fit(source, target, shared);
  omp_set_num_threads(threads);
  EXPECT_EQ(with.inlier_share, alone.inlier_share);
  EXPECT_EQ(with.rmse, alone.rmse);
  EXPECT_EQ(with.constraint, alone.constraint);
  EXPECT_EQ(with.weakest, alone.weakest);
  EXPECT_GT(with.inlier_share, 0.9);
  // Normals of another index, or fitted to another number of neighbours, are not used.
  const PointIndex other(test::street_sweep(truth, 3));
  SurfaceNormals foreign(other, icp.normal_neighbours), coarser(target, 30);
  EXPECT_EQ(registration_fit(source, target, shared, {}, &foreign).rmse, alone.rmse);
  EXPECT_EQ(registration_fit(source, target, shared, {}, &coarser).constraint, alone.constraint);
}

TEST(FitQuality, AMotionSlidAlongTheWallsIsPoor) {
  // Slid 2 m along the street: the walls still fit, the poles and boxes do not.
  const RigidMotion truth = moved_by(-2.5f, 0.f);
  const core::Points source = test::street_sweep(RigidMotion(), 1);
  const PointIndex target(test::street_sweep(truth, 2));
  const RegistrationFit fit = registration_fit(source, target, moved_by(-0.5f, 0.f));
  std::string why;
  EXPECT_TRUE(is_poor(fit, {}, &why));
  // Among what still lands, almost nothing faces along x.
  EXPECT_LT(fit.constraint.x(), 0.1);
  EXPECT_FALSE(why.empty());
}

TEST(FitQuality, ATunnelDoesNotConstrainItsAxis) {
  // Two walls only: every inlier's normal is ±y.
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  core::Points walls(4000, 3);
  for (Eigen::Index i = 0; i < walls.rows(); ++i) walls.row(i) << 60.f * u(rng) - 30.f, i % 2 ? 5.f : -5.f, 3.f * u(rng);
  const PointIndex target(walls);
  const RegistrationFit fit = registration_fit(walls, target, RigidMotion());
  EXPECT_DOUBLE_EQ(fit.inlier_share, 1.0);
  EXPECT_LT(fit.constraint.x(), 1e-3);
  EXPECT_LT(fit.weakest, 1e-3);
  std::string why;
  EXPECT_TRUE(is_poor(fit, {}, &why));
  EXPECT_NE(why.find("x"), std::string::npos) << why;
}

TEST(FitQuality, MeasuresARandomSubsetOfALargeSource) {
  const core::Points source = test::street_sweep(RigidMotion(), 1);
  const PointIndex target(test::street_sweep(RigidMotion(), 2));
  FitQualityOptions few;
  few.max_points = 1000;
  const RegistrationFit all = registration_fit(source, target, RigidMotion(), FitQualityOptions{});
  const RegistrationFit some = registration_fit(source, target, RigidMotion(), few);
  EXPECT_EQ(some.source_points, source.rows());
  EXPECT_NEAR(some.inlier_share, all.inlier_share, 0.03);
}

TEST(FitQuality, IsAllZerosForEmptyClouds) {
  const PointIndex target(test::street_sweep(RigidMotion(), 2));
  const RegistrationFit fit = registration_fit(core::Points(0, 3), target, RigidMotion());
  EXPECT_EQ(fit.inlier_share, 0.0);
  EXPECT_TRUE(is_poor(fit));
  const PointIndex empty{core::Points(0, 3)};
  EXPECT_EQ(registration_fit(test::street_sweep(RigidMotion(), 1), empty, RigidMotion()).inlier_share, 0.0);
}

}  // namespace
}  // namespace sceneflow::registration
