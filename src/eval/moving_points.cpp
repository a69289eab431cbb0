#include "sceneflow/eval/moving_points.hpp"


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
  const core::Points moved = pair.pos1 + *pair.flow;
  registration::RigidMotion ego;
  std::vector<std::int64_t> inliers = fit;
  // Most points are static in driving scenes, so refits on the inliers converge on the ego motion.
  for (int round = 0; round < 3 && inliers.size() >= 3; ++round) {
    ego = registration::fit_rigid_motion(core::select_rows(pair.pos1, inliers), core::select_rows(moved, inliers));
    const core::Points ego_moved = ego.apply(pair.pos1);
    std::vector<std::int64_t> next;
    for (std::int64_t i : fit) {
      if ((ego_moved.row(i) - moved.row(i)).norm() <= threshold) next.push_back(i);
    }
    if (next.size() < 3) break;
    inliers = std::move(next);
  }
  return ego;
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
  const core::Points ego_moved = ego->apply(pair.pos1);
  out.source = MotionSource::kEgoResidual;
  out.moving.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const auto r = static_cast<Eigen::Index>(i);
    out.moving[i] = (ego_moved.row(r) - moved.row(r)).norm() > threshold ? 1 : 0;
  }
  return out;
}

}  // namespace sceneflow::eval
