#include "sceneflow/registration/ego_motion.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

#include "sceneflow/core/error.hpp"
#include "street_fixture.hpp"
#include "support/rigid_motions.hpp"

namespace sceneflow::registration {
namespace {

core::Points random_cloud(std::int64_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(-10.f, 10.f);
  core::Points p(n, 3);
  for (std::int64_t i = 0; i < n; ++i) p.row(i) << u(rng), u(rng), 0.2f * u(rng);
  return p;
}

using test::yaw_motion;

// A pair built from first principles: static points move with the ego motion T; points of one object (rows
// [0, 20)) additionally move by their own rigid motion A in frame-1 coordinates, so their true position at
// t+dt in frame 2 is T·A·p.
struct Scene {
  core::FramePair pair;
  RigidMotion ego, object;
};

Scene make_scene() {
  Scene s;
  s.ego = yaw_motion(0.04f, {1.1f, -0.2f, 0.01f});
  s.object = yaw_motion(-0.1f, {0.6f, 0.3f, 0.f});
  s.pair.pos1 = random_cloud(200, 3);
  core::Points target = s.ego.apply(s.pair.pos1);
  target.topRows(20) = s.ego.apply(s.object.apply(s.pair.pos1.topRows(20)));
  s.pair.flow = target - s.pair.pos1;
  s.pair.pos2 = s.ego.apply(random_cloud(150, 4));
  s.pair.ego_motion = s.ego.matrix();
  return s;
}

TEST(EgoMotion, CompensationLeavesStaticPointsWithZeroResidual) {
  const Scene s = make_scene();
  const core::FramePair c = compensate(s.pair, s.ego);
  ASSERT_TRUE(c.flow.has_value());
  EXPECT_LT(c.flow->bottomRows(180).cwiseAbs().maxCoeff(), 1e-5f);
  // Moving points keep exactly their own motion, in frame-1 coordinates.
  const core::Points own = s.object.apply(s.pair.pos1.topRows(20)) - s.pair.pos1.topRows(20);
  EXPECT_LT((c.flow->topRows(20) - own).cwiseAbs().maxCoeff(), 1e-5f);
  // Frame 2 is mapped back into frame 1: the random cloud drawn for it comes back.
  EXPECT_LT((c.pos2 - random_cloud(150, 4)).cwiseAbs().maxCoeff(), 1e-4f);
  EXPECT_TRUE(c.ego_motion->isApprox(Eigen::Matrix4d::Identity()));
}

TEST(EgoMotion, ComposeUndoesCompensation) {
  const Scene s = make_scene();
  const core::FramePair c = compensate(s.pair, s.ego);
  const core::Points full = compose_flow(s.pair.pos1, s.ego, *c.flow);
  EXPECT_LT((full - *s.pair.flow).cwiseAbs().maxCoeff(), 1e-4f);
  // A zero residual is the ego flow T·p − p.
  const core::Points zero = core::Points::Zero(200, 3);
  EXPECT_LT((compose_flow(s.pair.pos1, s.ego, zero) - (s.ego.apply(s.pair.pos1) - s.pair.pos1)).cwiseAbs().maxCoeff(),
            1e-6f);
  EXPECT_THROW(compose_flow(s.pair.pos1, s.ego, core::Points::Zero(3, 3)), core::Error);
}

TEST(EgoMotion, PosesComeFromThePairAndIcpFromThePoints) {
  const Scene s = make_scene();
  EgoMotionOptions options;
  options.source = EgoMotion::kPoses;
  const RigidMotion from_poses = estimate_ego_motion(s.pair, s.pair.pos1, s.pair.pos2, options);
  EXPECT_TRUE(from_poses.rotation.isApprox(s.ego.rotation, 1e-6f));
  EXPECT_TRUE(from_poses.translation.isApprox(s.ego.translation, 1e-6f));

  core::FramePair no_poses = s.pair;
  no_poses.ego_motion.reset();
  EXPECT_THROW(estimate_ego_motion(no_poses, s.pair.pos1, s.pair.pos2, options), core::Error);

  // ICP on a cloud and its exact rigid image recovers the motion.
  options.source = EgoMotion::kIcp;
  const core::Points cloud = random_cloud(400, 9);
  const RigidMotion small = yaw_motion(0.01f, {0.3f, 0.1f, 0.f});
  const RigidMotion icp = estimate_ego_motion(no_poses, cloud, small.apply(cloud), options);
  EXPECT_LT((icp.apply(cloud) - small.apply(cloud)).cwiseAbs().maxCoeff(), 1e-3f);

  options.source = EgoMotion::kNone;
  const RigidMotion none = estimate_ego_motion(s.pair, s.pair.pos1, s.pair.pos2, options);
  EXPECT_TRUE(none.rotation.isIdentity());
  EXPECT_TRUE(none.translation.isZero());
}

TEST(EgoMotion, InverseAndMatrixRoundTrip) {
  const RigidMotion m = yaw_motion(0.3f, {1.f, 2.f, 3.f});
  const core::Points p = random_cloud(10, 1);
  EXPECT_LT((m.inverse().apply(m.apply(p)) - p).cwiseAbs().maxCoeff(), 1e-5f);
  const RigidMotion back = RigidMotion::from_matrix(m.matrix());
  EXPECT_TRUE(back.rotation.isApprox(m.rotation));
  EXPECT_TRUE(back.translation.isApprox(m.translation));
}

TEST(EgoMotion, ParsesItsNamesAndRejectsOthers) {
  EXPECT_EQ(parse_ego_motion("none"), EgoMotion::kNone);
  EXPECT_EQ(parse_ego_motion("icp"), EgoMotion::kIcp);
  EXPECT_EQ(parse_ego_motion("poses"), EgoMotion::kPoses);
  for (EgoMotion e : {EgoMotion::kNone, EgoMotion::kIcp, EgoMotion::kPoses}) EXPECT_EQ(parse_ego_motion(to_string(e)), e);
  try {
    parse_ego_motion("gps", "data.ego_motion");
    FAIL() << "no error";
  } catch (const core::ConfigError& e) {
    EXPECT_EQ(e.key(), "data.ego_motion");
  }
}

// The sensor drives 2.5 m forward along a wall-lined street between the sweeps (25 m/s at 10 Hz).
struct HighwayPair {
  RigidMotion truth = yaw_motion(0.003f, {-2.5f, 0.1f, 0.f});
  core::Points pos1 = test::street_sweep(RigidMotion(), 1);
  core::Points pos2 = test::street_sweep(truth, 2);
};

double error_of(const RigidMotion& found, const RigidMotion& truth, const core::Points& points) {
  return (found.apply(points) - truth.apply(points)).rowwise().norm().mean();
}

TEST(EgoMotion, IcpFromTheIdentitySlidesAlongTheStreetAndSaysSo) {
  const HighwayPair h;
  EgoMotionOptions o;
  o.source = EgoMotion::kIcp;
  o.icp.voxel_size = 0.3;
  o.search.radius = 0;
  const EgoMotionEstimate e = estimate_ego_motion_fit(core::FramePair(), h.pos1, h.pos2, o);
  EXPECT_GT(error_of(e.motion, h.truth, h.pos1), 0.5);
  ASSERT_TRUE(e.fit.has_value());
  EXPECT_TRUE(is_poor(*e.fit, o.fit));
  EXPECT_FALSE(e.searched);
}

TEST(EgoMotion, TheTranslationSearchFindsTheHighwayMotion) {
  const HighwayPair h;
  EgoMotionOptions o;
  o.source = EgoMotion::kIcp;
  o.icp.voxel_size = 0.3;
  const EgoMotionEstimate e = estimate_ego_motion_fit(core::FramePair(), h.pos1, h.pos2, o);
  EXPECT_LT(error_of(e.motion, h.truth, h.pos1), 0.05);
  EXPECT_TRUE(e.searched);
  ASSERT_TRUE(e.fit.has_value());
  EXPECT_FALSE(is_poor(*e.fit, o.fit)) << e.fit->inlier_share << " " << e.fit->constraint.transpose();
  // estimate_ego_motion gives the same motion.
  EXPECT_TRUE(estimate_ego_motion(core::FramePair(), h.pos1, h.pos2, o).translation.isApprox(e.motion.translation));
}

TEST(EgoMotion, ASmallMotionIsNotSearched) {
  const RigidMotion truth = yaw_motion(0.01f, {-0.8f, 0.05f, 0.f});
  const core::Points pos1 = test::street_sweep(RigidMotion(), 1), pos2 = test::street_sweep(truth, 2);
  EgoMotionOptions o;
  o.source = EgoMotion::kIcp;
  o.icp.voxel_size = 0.3;
  const EgoMotionEstimate e = estimate_ego_motion_fit(core::FramePair(), pos1, pos2, o);
  EXPECT_FALSE(e.searched);
  EXPECT_LT(error_of(e.motion, truth, pos1), 0.05);
  // ... and is exactly what ICP from the identity gives.
  const RigidMotion plain = icp_rigid_motion(pos1, pos2, o.icp);
  EXPECT_TRUE(plain.translation.isApprox(e.motion.translation));
  EXPECT_TRUE(plain.rotation.isApprox(e.motion.rotation));
}

TEST(EgoMotion, PosesCarryNoFit) {
  const Scene s = make_scene();
  EgoMotionOptions o;
  o.source = EgoMotion::kPoses;
  EXPECT_FALSE(estimate_ego_motion_fit(s.pair, s.pair.pos1, s.pair.pos2, o).fit.has_value());
}

}  // namespace
}  // namespace sceneflow::registration
