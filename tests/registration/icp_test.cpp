#include "sceneflow/registration/icp.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>
#include <vector>

#include "sceneflow/core/error.hpp"
#include "support/rigid_motions.hpp"

namespace sceneflow::registration {
namespace {

core::Points scene(std::int64_t n, std::uint64_t seed) {
  // Points on a few walls and boxes: enough structure to pin down all six degrees of freedom.
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(-6.f, 6.f), h(0.f, 2.f);
  core::Points p(n, 3);
  for (std::int64_t i = 0; i < n; ++i) {
    switch (i % 4) {
      case 0:
        p.row(i) << u(rng), 6.f, h(rng);
        break;
      case 1:
        p.row(i) << -6.f, u(rng), h(rng);
        break;
      case 2:
        p.row(i) << u(rng), u(rng), 0.f;
        break;
      default:
        p.row(i) << 2.f + 0.2f * u(rng), -2.f + 0.2f * u(rng), h(rng);
        break;
    }
  }
  return p;
}

using test::yaw_motion;

TEST(Icp, RecoversARigidMotionBetweenResampledSweeps) {
  const core::Points source = scene(3000, 1);
  const RigidMotion truth = yaw_motion(0.03f, {0.8f, -0.2f, 0.05f});
  // The target is the same scene, sampled differently, then moved.
  const core::Points target = truth.apply(scene(3000, 2));
  const RigidMotion got = icp_rigid_motion(source, target);
  const double error = (got.apply(source) - truth.apply(source)).rowwise().norm().maxCoeff();
  EXPECT_LT(error, 0.05);
  const double identity_error = (source - truth.apply(source)).rowwise().norm().mean();
  EXPECT_GT(identity_error, 0.5);
}

TEST(Icp, ExactCopyConvergesToTheExactMotion) {
  const core::Points source = scene(800, 3);
  const RigidMotion truth = yaw_motion(-0.02f, {0.3f, 0.4f, 0.f});
  const RigidMotion got = icp_rigid_motion(source, truth.apply(source));
  EXPECT_LT((got.apply(source) - truth.apply(source)).rowwise().norm().maxCoeff(), 1e-3);
}

TEST(Icp, EmptyOrTooFewPairsGiveTheIdentity) {
  const RigidMotion a = icp_rigid_motion(core::Points(0, 3), scene(10, 4));
  EXPECT_TRUE(a.rotation.isIdentity());
  EXPECT_TRUE(a.translation.isZero());
  core::Points far = scene(10, 5);
  far.array() += 100.f;  // nothing within the correspondence limit
  const RigidMotion b = icp_rigid_motion(scene(10, 6), far);
  EXPECT_TRUE(b.translation.isZero());
}

// Two walls and a floor (normals x, y, z) sampled on a 0.5 m grid starting at `offset` along each plane's two
// axes, as two sweeps sample one surface at different places; plus, if `box`, a 1 m box of 0.1 m spacing.
core::Points gridded_room(float offset, bool box) {
  std::vector<Eigen::Vector3f> points;
  for (int a = 0; a < 24; ++a) {
    for (int b = 0; b < 24; ++b) {
      const float u = -6.f + offset + 0.5f * static_cast<float>(a);
      const float v = -6.f + offset + 0.5f * static_cast<float>(b);
      points.emplace_back(-6.f, u, v);  // wall, normal x
      points.emplace_back(u, 6.f, v);   // wall, normal y
      points.emplace_back(u, v, -6.f);  // floor, normal z
    }
  }
  if (box) {
    for (int a = 0; a <= 10; ++a) {
      for (int b = 0; b <= 10; ++b) {
        for (int c = 0; c <= 10; ++c) {
          if (a % 10 != 0 && b % 10 != 0 && c % 10 != 0) continue;  // the box's faces only
          points.emplace_back(1.f + 0.1f * static_cast<float>(a), 1.f + 0.1f * static_cast<float>(b),
                              -2.f + 0.1f * static_cast<float>(c));
        }
      }
    }
  }
  core::Points p(static_cast<Eigen::Index>(points.size()), 3);
  for (std::size_t i = 0; i < points.size(); ++i) p.row(static_cast<Eigen::Index>(i)) = points[i].transpose();
  return p;
}

double motion_error(const RigidMotion& got, const RigidMotion& truth, const core::Points& points) {
  return (got.apply(points) - truth.apply(points)).rowwise().norm().maxCoeff();
}

IcpOptions with_metric(IcpMetric metric) {
  IcpOptions o;
  o.metric = metric;
  return o;
}

TEST(Icp, PointToPlaneRemovesTheBiasOfResampledSurfaces) {
  // Frame 2 samples every surface 0.15 m along its grid from frame 1's samples: the nearest point of each
  // sample is offset along the surface, which pulls point-to-point ICP off the true motion; point-to-plane
  // residuals measure only the distance across the surface.
  const core::Points source = gridded_room(0.f, false);
  const RigidMotion truth = yaw_motion(0.02f, {0.6f, -0.3f, 0.05f});
  const core::Points target = truth.apply(gridded_room(0.15f, false));
  const double point =
      motion_error(icp_rigid_motion(source, target, with_metric(IcpMetric::kPointToPoint)), truth, source);
  const double plane =
      motion_error(icp_rigid_motion(source, target, with_metric(IcpMetric::kPointToPlane)), truth, source);
  // (What is left of point-to-plane's error comes from the edges, where a neighbourhood spans two planes.)
  EXPECT_GT(point, 0.1) << "plane " << plane;
  EXPECT_LT(plane, 0.01) << "point " << point;
}

TEST(Icp, RobustPointToPlaneIgnoresAnObjectThatMoved) {
  // A box (a fifth of the points) moves 0.2 m more than the room: within the correspondence limit, so
  // point-to-point ICP averages it in; the robust weights of point-to-plane leave it out.
  const RigidMotion truth = yaw_motion(-0.01f, {0.8f, 0.1f, 0.f});
  const core::Points source = gridded_room(0.f, true);
  core::Points moved_scene = gridded_room(0.f, true);
  const Eigen::Index room = gridded_room(0.f, false).rows();
  moved_scene.bottomRows(moved_scene.rows() - room).col(0).array() += 0.2f;
  const core::Points target = truth.apply(moved_scene);
  const core::Points walls = source.topRows(room);
  const double point =
      motion_error(icp_rigid_motion(source, target, with_metric(IcpMetric::kPointToPoint)), truth, walls);
  const double plane =
      motion_error(icp_rigid_motion(source, target, with_metric(IcpMetric::kPointToPlane)), truth, walls);
  EXPECT_GT(point, 0.02);
  EXPECT_LT(plane, 0.005);
  IcpOptions plain = with_metric(IcpMetric::kPointToPlane);
  plain.robust_scale = 0.0;  // every pair within the limit weighs alike: the box pulls again
  EXPECT_GT(motion_error(icp_rigid_motion(source, target, plain), truth, walls), 2.0 * plane);
}

TEST(Icp, VoxelsKeepADenselySampledNearObjectFromOutweighingTheScene) {
  // The room moves by the ego motion; a box near the sensor, sampled ten times as densely as the room and
  // holding most of the points, moves with the sensor (a car driving alongside). Point by point it wins; one
  // point per 0.5 m voxel, the room does.
  const RigidMotion truth = yaw_motion(0.005f, {0.2f, 0.f, 0.f});  // under half the room's 0.5 m grid
  const core::Points room = gridded_room(0.f, false);
  std::vector<Eigen::Vector3f> box;
  for (int a = 0; a <= 50; ++a) {
    for (int b = 0; b <= 50; ++b) {
      for (int c = 0; c <= 50; ++c) {
        if (a % 50 != 0 && b % 50 != 0 && c % 50 != 0) continue;  // faces only, 2 cm apart
        box.emplace_back(1.f + 0.02f * static_cast<float>(a), -3.f + 0.02f * static_cast<float>(b),
                         -2.f + 0.02f * static_cast<float>(c));
      }
    }
  }
  core::Points source(room.rows() + static_cast<Eigen::Index>(box.size()), 3);
  source.topRows(room.rows()) = room;
  for (std::size_t i = 0; i < box.size(); ++i) source.row(room.rows() + static_cast<Eigen::Index>(i)) = box[i];
  core::Points target = source;
  target.topRows(room.rows()) = truth.apply(room);
  ASSERT_GT(source.rows() - room.rows(), 5 * room.rows());

  IcpOptions o;
  EXPECT_GT(motion_error(icp_rigid_motion(source, target, o), truth, room), 0.1);
  o.voxel_size = 0.5;
  EXPECT_LT(motion_error(icp_rigid_motion(source, target, o), truth, room), 0.005);
}

TEST(Icp, MetricNamesParseAndUnknownOnesNameTheKey) {
  for (const IcpMetric m : {IcpMetric::kPointToPoint, IcpMetric::kPointToPlane}) {
    EXPECT_EQ(parse_icp_metric(to_string(m)), m);
  }
  try {
    parse_icp_metric("point-to-line", "--icp-metric");
    FAIL() << "no error";
  } catch (const core::ConfigError& e) {
    EXPECT_EQ(e.key(), "--icp-metric");
  }
}

}  // namespace
}  // namespace sceneflow::registration
