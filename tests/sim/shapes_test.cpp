#include "sceneflow/sim/shapes.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "sceneflow/sim/random.hpp"

namespace sceneflow::sim {
namespace {

using Eigen::Vector3d;

TEST(ShapeIntersection, BoxFaceHitMatchesAnalyticDistanceAndNormal) {
  const Shape box = Shape::box(Vector3d(1, 2, 3), Eigen::Isometry3d::Identity());
  const auto hit = intersect_local(box, Vector3d(-5, 0.5, -1), Vector3d(1, 0, 0), 0, 100);
  ASSERT_TRUE(hit);
  EXPECT_DOUBLE_EQ(hit->t, 4.0);
  EXPECT_TRUE(hit->normal.isApprox(Vector3d(-1, 0, 0)));
}

TEST(ShapeIntersection, BoxHitFromInsideIsTheExitFace) {
  const Shape box = Shape::box(Vector3d(1, 2, 3), Eigen::Isometry3d::Identity());
  const auto hit = intersect_local(box, Vector3d(0, 0, 0), Vector3d(0, 0, 1), 0, 100);
  ASSERT_TRUE(hit);
  EXPECT_DOUBLE_EQ(hit->t, 3.0);
  EXPECT_TRUE(hit->normal.isApprox(Vector3d(0, 0, -1)));  // faces the origin
}

TEST(ShapeIntersection, BoxMissAndRangeLimit) {
  const Shape box = Shape::box(Vector3d(1, 1, 1), Eigen::Isometry3d::Identity());
  EXPECT_FALSE(intersect_local(box, Vector3d(-5, 1.5, 0), Vector3d(1, 0, 0), 0, 100));
  EXPECT_FALSE(intersect_local(box, Vector3d(-5, 0, 0), Vector3d(1, 0, 0), 0, 3.9));
  EXPECT_FALSE(intersect_local(box, Vector3d(5, 0, 0), Vector3d(1, 0, 0), 0, 100));  // behind
}

TEST(ShapeIntersection, CylinderSideHitMatchesCircleGeometry) {
  const Shape cyl = Shape::cylinder(1.0, 2.0, Eigen::Isometry3d::Identity());
  const auto hit = intersect_local(cyl, Vector3d(-5, 0.6, 0.5), Vector3d(1, 0, 0), 0, 100);
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->t, 5.0 - std::sqrt(1.0 - 0.36), 1e-12);
  EXPECT_TRUE(hit->normal.isApprox(Vector3d(-0.8, 0.6, 0), 1e-12));
}

TEST(ShapeIntersection, CylinderCapHitAndMissAboveTheCap) {
  const Shape cyl = Shape::cylinder(1.0, 2.0, Eigen::Isometry3d::Identity());
  const auto cap = intersect_local(cyl, Vector3d(0.3, 0.2, 10), Vector3d(0, 0, -1), 0, 100);
  ASSERT_TRUE(cap);
  EXPECT_DOUBLE_EQ(cap->t, 8.0);
  EXPECT_TRUE(cap->normal.isApprox(Vector3d(0, 0, 1)));
  EXPECT_FALSE(intersect_local(cyl, Vector3d(-5, 0, 2.5), Vector3d(1, 0, 0), 0, 100));
}

TEST(ShapeIntersection, EllipsoidHitMatchesImplicitEquation) {
  const Vector3d semi(2, 1, 0.5);
  const Shape e = Shape::ellipsoid(semi, Eigen::Isometry3d::Identity());
  const auto axis = intersect_local(e, Vector3d(-7, 0, 0), Vector3d(1, 0, 0), 0, 100);
  ASSERT_TRUE(axis);
  EXPECT_NEAR(axis->t, 5.0, 1e-12);
  Random rng(3);
  int hits = 0;
  for (int k = 0; k < 500; ++k) {
    const Vector3d o(rng.uniform(-6, 6), rng.uniform(-6, 6), rng.uniform(-6, 6));
    const Vector3d target(rng.uniform(-1.5, 1.5), rng.uniform(-0.8, 0.8), rng.uniform(-0.4, 0.4));
    if (o.cwiseQuotient(semi).squaredNorm() <= 1 || target.cwiseQuotient(semi).squaredNorm() >= 1) continue;
    const Vector3d d = (target - o).normalized();
    const auto hit = intersect_local(e, o, d, 0, 100);
    ASSERT_TRUE(hit) << "a ray towards an interior point must hit";
    const Vector3d p = o + hit->t * d;
    EXPECT_NEAR(p.cwiseQuotient(semi).squaredNorm(), 1.0, 1e-9);
    EXPECT_LT(hit->normal.dot(d), 0.0);
    ++hits;
  }
  EXPECT_GT(hits, 100);
}

TEST(ShapeIntersection, RectangleIsTwoSidedAndFinite) {
  const Shape r = Shape::rectangle(1.0, 2.0, Eigen::Isometry3d::Identity());
  const auto down = intersect_local(r, Vector3d(0.5, 1.5, 3), Vector3d(0, 0, -1), 0, 100);
  const auto up = intersect_local(r, Vector3d(0.5, 1.5, -3), Vector3d(0, 0, 1), 0, 100);
  ASSERT_TRUE(down && up);
  EXPECT_DOUBLE_EQ(down->t, 3.0);
  EXPECT_DOUBLE_EQ(up->t, 3.0);
  EXPECT_TRUE(down->normal.isApprox(Vector3d(0, 0, 1)));
  EXPECT_TRUE(up->normal.isApprox(Vector3d(0, 0, -1)));
  EXPECT_FALSE(intersect_local(r, Vector3d(1.1, 0, 3), Vector3d(0, 0, -1), 0, 100));
  EXPECT_FALSE(intersect_local(r, Vector3d(-5, 0, 0), Vector3d(1, 0, 0), 0, 100));  // parallel
}

TEST(ShapeBounds, ContainSurfacePointsOfRotatedShapes) {
  Random rng(11);
  for (int k = 0; k < 50; ++k) {
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear() = Eigen::AngleAxisd(rng.uniform(0, 3), Vector3d(rng.uniform(-1, 1), rng.uniform(-1, 1), 1).normalized())
                        .toRotationMatrix();
    pose.translation() = Vector3d(rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-5, 5));
    const Vector3d size(rng.uniform(0.1, 2), rng.uniform(0.1, 2), rng.uniform(0.1, 2));
    for (const Shape& s : {Shape::box(size, pose), Shape::cylinder(size.x(), size.z(), pose),
                           Shape::ellipsoid(size, pose)}) {
      const Aabb b = shape_bounds(s, pose);
      // Rays from far away towards the centre hit the surface inside the bounds.
      for (int r = 0; r < 20; ++r) {
        const Vector3d dir = Vector3d(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)).normalized();
        const Vector3d o_local = pose.inverse() * (pose.translation() - 50 * dir);
        const auto hit = intersect_local(s, o_local, pose.linear().transpose() * dir, 0, 100);
        ASSERT_TRUE(hit);
        const Vector3d p = pose.translation() - 50 * dir + hit->t * dir;
        EXPECT_TRUE((p.array() >= b.lo.array() - 1e-9).all() && (p.array() <= b.hi.array() + 1e-9).all());
      }
    }
  }
}

TEST(ShapeArea, MatchesClosedForms) {
  const Eigen::Isometry3d id = Eigen::Isometry3d::Identity();
  EXPECT_DOUBLE_EQ(shape_area(Shape::box(Vector3d(1, 2, 3), id)), 2 * (2 * 4 + 4 * 6 + 2 * 6));
  EXPECT_NEAR(shape_area(Shape::cylinder(1, 1, id)), 2 * M_PI * 2 + 2 * M_PI, 1e-12);
  EXPECT_NEAR(shape_area(Shape::ellipsoid(Vector3d(1, 1, 1), id)), 4 * M_PI, 1e-9);
  EXPECT_DOUBLE_EQ(shape_area(Shape::rectangle(1, 2, id)), 8.0);
}

}  // namespace
}  // namespace sceneflow::sim
