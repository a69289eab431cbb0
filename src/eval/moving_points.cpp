#include "sceneflow/eval/moving_points.hpp"

#include "sceneflow/core/error.hpp"
#include "sceneflow/registration/odometry.hpp"

namespace sceneflow::eval {

std::string to_string(MotionSource source) {
  switch (source) {
    case MotionSource::kNone:
      return "none";
    case MotionSource::kLabels:
      return "labels";
    case MotionSource::kEgoResidual:
      return "ego_residual";
  }
  return "none";
}

std::optional<registration::RigidMotion> fitted_ego_motion(const core::FramePair& pair, float threshold,
                                                           const std::vector<std::uint8_t>* exclude) {
  const auto n = static_cast<std::size_t>(pair.pos1.rows());
  if (!pair.flow || n == 0) return std::nullopt;
  std::vector<std::int64_t> fit;
  for (std::size_t i = 0; i < n; ++i) {
    if (!exclude || (*exclude)[i] == 0) fit.push_back(static_cast<std::int64_t>(i));
  }
  if (fit.size() < 3) return std::nullopt;
  // Most points are static in driving scenes, so three fits, each on the last one's inliers, converge on the
  // ego motion.
  registration::RobustFitOptions trimmed;
  trimmed.median_factor = 0.0f;
  trimmed.min_threshold = trimmed.max_threshold = threshold;
  trimmed.max_rounds = 2;
  const core::Points from = core::select_rows(pair.pos1, fit);
  return registration::fit_rigid_motion_robust(from, from + core::select_rows(*pair.flow, fit), trimmed).motion;
}

MovingMask moving_points(const core::FramePair& pair, float threshold, const std::vector<std::uint8_t>* exclude) {
  MovingMask out;
  const auto n = static_cast<std::size_t>(pair.pos1.rows());
  if (const auto it = pair.labels.find("moving"); it != pair.labels.end() && it->second.size() == n) {
    out.source = MotionSource::kLabels;
    out.moving.resize(n);
    for (std::size_t i = 0; i < n; ++i) out.moving[i] = it->second[i] != 0 ? 1 : 0;
    return out;
  }
  const std::optional<registration::RigidMotion> ego = fitted_ego_motion(pair, threshold, exclude);
  if (!ego) return out;
  const core::Points moved = pair.pos1 + *pair.flow;
  const core::Points ego_moved = static_positions(pair, *ego);
  out.source = MotionSource::kEgoResidual;
  out.moving.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const auto r = static_cast<Eigen::Index>(i);
    out.moving[i] = (ego_moved.row(r) - moved.row(r)).norm() > threshold ? 1 : 0;
  }
  return out;
}

std::optional<registration::RigidMotion> scoring_ego_motion(const core::FramePair& pair,
                                                            const std::vector<std::uint8_t>& scored,
                                                            float fit_threshold) {
  if (pair.ego_motion) return registration::RigidMotion::from_matrix(*pair.ego_motion);
  std::vector<std::uint8_t> exclude(scored.size());
  for (std::size_t i = 0; i < scored.size(); ++i) exclude[i] = scored[i] ? 0 : 1;
  return fitted_ego_motion(pair, fit_threshold, &exclude);
}

core::Points static_positions(const core::FramePair& pair, const registration::RigidMotion& ego) {
  const auto it = pair.labels.find("time_us");
  if (it == pair.labels.end()) return ego.apply(pair.pos1);
  if (it->second.size() != static_cast<std::size_t>(pair.pos1.rows())) {
    throw core::Error("the pair's time_us labels do not cover frame 1");
  }
  if (!pair.dt || !(*pair.dt > 0)) throw core::Error("the pair has point times (time_us) but no positive dt");
  // registration::deskew moves a point at fraction s of the pair by (s - 0.5) of the motion over the pair.
  std::vector<double> fractions(it->second.size());
  for (std::size_t i = 0; i < fractions.size(); ++i) fractions[i] = 0.5 + 1e-6 * it->second[i] / *pair.dt;
  return ego.apply(registration::deskew(pair.pos1, fractions, ego.inverse().matrix()));
}

}  // namespace sceneflow::eval
