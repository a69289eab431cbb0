#include "sceneflow/registration/icp.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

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

}  // namespace
}  // namespace sceneflow::registration
