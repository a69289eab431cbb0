// The deskewing stage of the flow pipeline: on the simulator's rolling-shutter pairs, whose ground truth takes
// each point from its own firing time to frame 2's mid-sweep time, and on hand-placed points.

#include "sceneflow/infer/deskew.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "sceneflow/core/error.hpp"
#include "sceneflow/infer/refine.hpp"
#include "sceneflow/sim/ground_truth.hpp"
#include "sim/sim_fixtures.hpp"

namespace sceneflow::infer {
namespace {

sim::World moving_ego(sim::World w, double speed) { return test::EgoPath{0.0, -1.0, 0.05, speed, 0.1}.on(std::move(w)); }

sim::SensorConfig rolling_sensor() {
  sim::SensorConfig s = test::small_sensor();
  s.rolling_shutter = true;
  s.rate_hz = 10.0;
  return s;
}

data::GroundRemovalOptions label_ground() {
  data::GroundRemovalOptions g;
  g.method = data::GroundRemoval::kLabels;
  return g;
}

// Largest end-point error over the points of `pair` that `keep` accepts.
template <typename Keep>
double worst_error(const core::FramePair& pair, const core::Points& flow, Keep keep) {
  double worst = 0;
  for (Eigen::Index i = 0; i < pair.pos1.rows(); ++i) {
    if (keep(static_cast<std::size_t>(i))) worst = std::max(worst, static_cast<double>((flow.row(i) - pair.flow->row(i)).norm()));
  }
  return worst;
}

TEST(Deskew, TheExactEgoMotionOnDeskewedFramesGivesTheStaticWorldsFlowAtEachPointsOwnTime) {
  const sim::World w = moving_ego(test::static_street(), 14.0);
  const core::FramePair pair = sim::simulate_pair(w, rolling_sensor(), 0.2, 0.1, 3);
  registration::EgoMotionOptions poses;
  poses.source = registration::EgoMotion::kPoses;
  const auto is_static = [&](std::size_t i) { return pair.labels.at("moving")[i] == 0; };

  // As recorded, one rigid motion cannot give a rolling-shutter sweep's flow: 14 m/s over half a sweep is 0.7 m.
  const FlowPrediction raw = predict_rigid(pair, label_ground(), poses);
  EXPECT_GT(worst_error(pair, raw.flow, is_static), 0.3);

  const std::optional<registration::RigidMotion> ego = deskew_motion(pair, label_ground(), poses);
  ASSERT_TRUE(ego);
  const DeskewedPair d = deskew_pair(pair, *ego, sweeps_per_pair(pair, 10.0));
  FlowPrediction p = predict_rigid(d.pair, label_ground(), poses);
  undo_deskew(pair, d, p);
  // What is left is the deskew's straight-line share of a turning motion: about 5 mm at worst here.
  EXPECT_LT(worst_error(pair, p.flow, is_static), 0.01);
}

TEST(Deskew, IcpFindsTheMotionToDeskewByFromTheRecordedSweeps) {
  const sim::World w = moving_ego(test::static_street(), 10.0);
  const core::FramePair pair = sim::simulate_pair(w, rolling_sensor(), 0.0, 0.1, 5);
  registration::EgoMotionOptions icp;
  icp.source = registration::EgoMotion::kIcp;
  const std::optional<registration::RigidMotion> ego = deskew_motion(pair, label_ground(), icp);
  ASSERT_TRUE(ego);
  const registration::RigidMotion exact = registration::RigidMotion::from_matrix(*pair.ego_motion);
  EXPECT_LT((ego->translation - exact.translation).norm(), 0.03);
  registration::EgoMotionOptions none;
  EXPECT_FALSE(deskew_motion(pair, label_ground(), none));
}

TEST(Deskew, MotionBeyondTheSensorsIsRescaledToTheTimeLeftUntilFrameTwo) {
  // Still sensor (identity ego motion): deskewing changes nothing, and a point that moves by v between its
  // firing times in the two sweeps has 1 + (0.5 - time) of v to go until frame 2's mid-sweep instant.
  core::FramePair pair;
  pair.pos1.resize(3, 3);
  pair.pos1 << -10, 0, 0,  // behind: the sweep's start (time 0)
      0, 10, 0,            // left: a quarter of the sweep
      10, 0, 0;            // ahead: mid-sweep
  pair.pos2 = pair.pos1;
  pair.dt = 0.1;
  const DeskewedPair d = deskew_pair(pair, registration::RigidMotion{}, sweeps_per_pair(pair, 10.0));
  EXPECT_TRUE(d.pair.pos1.isApprox(pair.pos1));
  FlowPrediction p;
  p.flow = core::Points::Zero(3, 3);
  p.flow.col(0).setConstant(1.0f);  // 1 m along x each
  undo_deskew(pair, d, p);
  EXPECT_NEAR(p.flow(0, 0), 1.5, 1e-5);
  EXPECT_NEAR(p.flow(1, 0), 1.25, 1e-5);
  EXPECT_NEAR(p.flow(2, 0), 1.0, 1e-5);
  // Over a pair two sweeps apart, the same shares of one sweep weigh half as much.
  pair.dt = 0.2;
  const DeskewedPair two = deskew_pair(pair, registration::RigidMotion{}, sweeps_per_pair(pair, 10.0));
  EXPECT_EQ(two.sweeps_per_pair, 2.0);
  FlowPrediction q;
  q.flow = core::Points::Zero(3, 3);
  q.flow.col(0).setConstant(1.0f);
  undo_deskew(pair, two, q);
  EXPECT_NEAR(q.flow(0, 0), 1.25, 1e-5);
}

TEST(Deskew, SweepsPerPairFollowsDtAndRefusesABadRate) {
  core::FramePair pair;
  EXPECT_EQ(sweeps_per_pair(pair, 10.0), 1.0);  // no dt
  pair.dt = 0.5;
  EXPECT_EQ(sweeps_per_pair(pair, 10.0), 5.0);
  pair.dt = 0.05;
  EXPECT_EQ(sweeps_per_pair(pair, 10.0), 1.0);
  EXPECT_THROW(sweeps_per_pair(pair, 0.0), core::ConfigError);
  EXPECT_THROW(sweeps_per_pair(pair, std::nan("")), core::ConfigError);
  EXPECT_THROW(deskew_pair(pair, registration::RigidMotion{}, 0.5), core::Error);
}

}  // namespace
}  // namespace sceneflow::infer
