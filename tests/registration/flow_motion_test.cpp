#include "sceneflow/registration/flow_motion.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "sceneflow/core/error.hpp"
#include "support/rigid_motions.hpp"

namespace sceneflow::registration {
namespace {

using test::yaw_motion;

// Two walls, a floor and a post, the kind of structure a sweep of a street holds; `box` marks the post's points.
core::Points street(std::int64_t n, std::uint64_t seed, std::vector<std::uint8_t>* box = nullptr) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(-6.f, 6.f), h(0.f, 2.f), small(-0.3f, 0.3f);
  core::Points p(n, 3);
  if (box) box->assign(static_cast<std::size_t>(n), 0);
  for (std::int64_t i = 0; i < n; ++i) {
    switch (i % 5) {
      case 0:
      case 1:
        p.row(i) << u(rng), 6.f, h(rng);  // a wall along the street: it pins y only
        break;
      case 2:
        p.row(i) << -6.f, u(rng), h(rng);  // a wall across it: x
        break;
      case 3:
        p.row(i) << u(rng), u(rng), -1.f;  // a floor: z
        break;
      default:
        p.row(i) << 2.f + small(rng), -2.f + small(rng), h(rng);
        if (box) (*box)[static_cast<std::size_t>(i)] = 1;
        break;
    }
  }
  return p;
}

// The flow of a still street seen by a moving sensor (motion `truth`), as a patch-wise network estimates it:
// right across each surface, off along it (a slide the surface does not show), and the post moving on its own.
core::Points estimated_flow(const core::Points& p, const RigidMotion& truth, const std::vector<std::uint8_t>& box) {
  core::Points flow = truth.apply(p) - p;
  for (Eigen::Index i = 0; i < p.rows(); ++i) {
    if (box[static_cast<std::size_t>(i)]) {
      flow.row(i) += Eigen::RowVector3f(1.0f, 0.6f, 0.f);
    } else if (p(i, 1) == 6.f) {
      flow(i, 0) -= 0.3f;  // the wall along the street slides back: the usual bias towards slower motion
    } else if (p(i, 0) == -6.f) {
      flow(i, 1) += 0.2f;
    } else {
      flow(i, 0) += 0.1f;
      flow(i, 1) -= 0.1f;
    }
  }
  return flow;
}

std::int64_t count_of(const std::vector<std::uint8_t>& mask) { return std::count(mask.begin(), mask.end(), 1); }

double max_error(const RigidMotion& got, const RigidMotion& truth, const core::Points& p) {
  return (got.apply(p) - truth.apply(p)).rowwise().norm().maxCoeff();
}

TEST(RobustRigidFit, LeavesOutTheMinorityThatMovesOtherwise) {
  const core::Points from = street(2000, 1);
  const RigidMotion truth = yaw_motion(0.02f, {0.9f, 0.1f, 0.f});
  core::Points to = truth.apply(from);
  std::vector<std::uint8_t> outlier(2000, 0);
  for (Eigen::Index i = 0; i < 2000; i += 4) {  // a quarter moves 1.5 m on its own
    to.row(i) += Eigen::RowVector3f(1.5f, -0.5f, 0.f);
    outlier[static_cast<std::size_t>(i)] = 1;
  }
  EXPECT_GT(max_error(fit_rigid_motion(from, to), truth, from), 0.2);  // the plain fit is pulled away
  const RobustFit fit = fit_rigid_motion_robust(from, to);
  EXPECT_LT(max_error(fit.motion, truth, from), 1e-3);
  EXPECT_EQ(count_of(fit.inlier), 1500);
  for (std::size_t i = 0; i < outlier.size(); ++i) ASSERT_EQ(fit.inlier[i], outlier[i] ? 0 : 1) << i;
}

TEST(RobustRigidFit, FewPointsAndBadSizes) {
  core::Points from(2, 3), to(2, 3);
  from << 0, 0, 0, 1, 0, 0;
  to = from.rowwise() + Eigen::RowVector3f(0.5f, 0.f, 0.f);
  const RobustFit fit = fit_rigid_motion_robust(from, to);
  EXPECT_NEAR(fit.motion.translation.x(), 0.5f, 1e-6f);
  EXPECT_EQ(count_of(fit.inlier), 2);
  EXPECT_THROW(fit_rigid_motion_robust(from, core::Points(3, 3)), core::Error);
}

TEST(FlowMotion, ReadsTheSensorsMotionOffAFlowThatSlidesAlongSurfaces) {
  std::vector<std::uint8_t> box;
  const core::Points p = street(6000, 2, &box);
  const RigidMotion truth = yaw_motion(0.015f, {0.8f, -0.1f, 0.02f});
  const core::Points flow = estimated_flow(p, truth, box);
  // Fitting the flow vectors carries the slides into the motion...
  const RobustFit vectors = fit_rigid_motion_robust(p, p + flow);
  EXPECT_GT(max_error(vectors.motion, truth, p), 0.1);
  // ...registering against the moved surfaces does not.
  const FlowMotion got = rigid_motion_of_flow(p, flow);
  EXPECT_LT(max_error(got.motion, truth, p), 0.03);
  std::int64_t post_agreeing = 0, still_agreeing = 0, still = 0;
  for (std::size_t i = 0; i < box.size(); ++i) {
    if (box[i]) {
      post_agreeing += got.agrees[i];
    } else {
      still_agreeing += got.agrees[i];
      ++still;
    }
  }
  EXPECT_EQ(post_agreeing, 0);
  EXPECT_GT(still_agreeing, still * 99 / 100);
}

TEST(FlowMotion, AFlowThatIsRigidAlreadyKeepsItsMotionExactly) {
  const core::Points p = street(3000, 4);
  const RigidMotion truth = yaw_motion(0.02f, {0.6f, 0.3f, 0.01f});
  const FlowMotion got = rigid_motion_of_flow(p, truth.apply(p) - p);
  EXPECT_LT(max_error(got.motion, truth, p), 1e-4);
  EXPECT_EQ(count_of(got.agrees), 3000);
}

TEST(FlowMotion, AgreementWithAGivenMotion) {
  std::vector<std::uint8_t> box;
  const core::Points p = street(3000, 3, &box);
  const RigidMotion truth = yaw_motion(-0.01f, {0.5f, 0.2f, 0.f});
  const core::Points flow = estimated_flow(p, truth, box);
  const FlowMotion agree = agreement_with(p, flow, truth);
  // The slides (≤ 0.3 m along a surface) agree, but for a few points by a wall's end that the slide uncovers;
  // the post (1.17 m off) does not.
  std::int64_t still_agreeing = 0, still = 0;
  for (std::size_t i = 0; i < box.size(); ++i) {
    if (box[i]) {
      ASSERT_EQ(agree.agrees[i], 0) << i;
    } else {
      still_agreeing += agree.agrees[i];
      ++still;
    }
  }
  EXPECT_GT(still_agreeing, still * 97 / 100);
  // Far from any motion the flow carries: nothing agrees.
  EXPECT_EQ(count_of(agreement_with(p, flow, yaw_motion(0.f, {3.f, 0.f, 0.f})).agrees), 0);
  EXPECT_THROW(rigid_motion_of_flow(p, core::Points(3, 3)), core::Error);
  EXPECT_THROW(agreement_with(p, core::Points(3, 3), truth), core::Error);
}

}  // namespace
}  // namespace sceneflow::registration
