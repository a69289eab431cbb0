#include "sceneflow/infer/deskew.hpp"

#include <cmath>
#include <string>

#include "sceneflow/core/error.hpp"
#include "sceneflow/infer/refine.hpp"
#include "sceneflow/registration/odometry.hpp"

namespace sceneflow::infer {

double sweeps_per_pair(const core::FramePair& pair, double sweep_rate_hz) {
  if (!(sweep_rate_hz > 0) || !std::isfinite(sweep_rate_hz)) {
    throw core::ConfigError("sweep_rate_hz", "must be a positive number, got " + std::to_string(sweep_rate_hz));
  }
  if (!pair.dt || !(*pair.dt > 0)) return 1.0;
  return std::max(1.0, std::round(*pair.dt * sweep_rate_hz));
}

namespace {

// Times stretched so that registration::deskew, given the motion over the whole pair, moves each point by its
// share of one sweep's motion.
std::vector<double> pair_fractions(const std::vector<double>& times, double sweeps) {
  std::vector<double> out(times.size());
  for (std::size_t i = 0; i < times.size(); ++i) out[i] = 0.5 + (times[i] - 0.5) / sweeps;
  return out;
}

}  // namespace

DeskewedPair deskew_pair(const core::FramePair& pair, const registration::RigidMotion& ego, double sweeps) {
  if (!(sweeps >= 1.0)) throw core::Error("deskew: sweeps per pair must be >= 1, got " + std::to_string(sweeps));
  DeskewedPair d;
  d.ego = ego;
  d.sweeps_per_pair = sweeps;
  d.times1 = registration::azimuth_times(pair.pos1);
  // The sensor's pose at frame 2 in its frame at frame 1: the inverse of the map T of frame-1 points.
  const Eigen::Matrix4d sensor_motion = ego.inverse().matrix();
  d.pair = pair;
  d.pair.pos1 = registration::deskew(pair.pos1, pair_fractions(d.times1, sweeps), sensor_motion);
  d.pair.pos2 = registration::deskew(pair.pos2, pair_fractions(registration::azimuth_times(pair.pos2), sweeps),
                                     sensor_motion);
  if (pair.flow) d.pair.flow = (pair.pos1 + *pair.flow - d.pair.pos1).eval();
  return d;
}

void undo_deskew(const core::FramePair& raw, const DeskewedPair& d, FlowPrediction& p) {
  const core::Points& pos1 = d.pair.pos1;
  if (p.flow.rows() != pos1.rows() || raw.pos1.rows() != pos1.rows()) {
    throw core::Error("deskew: the flow, the deskewed and the recorded frame 1 differ in length");
  }
  const core::Points static_target = d.ego.apply(pos1);
  for (Eigen::Index i = 0; i < pos1.rows(); ++i) {
    const Eigen::RowVector3f target = pos1.row(i) + p.flow.row(i);
    const Eigen::RowVector3f own = target - static_target.row(i);  // the motion beyond the sensor's
    const float scale = static_cast<float>(1.0 + (0.5 - d.times1[static_cast<std::size_t>(i)]) / d.sweeps_per_pair);
    p.flow.row(i) = static_target.row(i) + scale * own - raw.pos1.row(i);
  }
}

std::optional<registration::RigidMotion> deskew_motion(const core::FramePair& pair,
                                                       const data::GroundRemovalOptions& ground,
                                                       const registration::EgoMotionOptions& ego) {
  if (ego.source == registration::EgoMotion::kNone) return std::nullopt;
  return predict_rigid(pair, ground, ego).ego_motion;
}

}  // namespace sceneflow::infer
