#include "sceneflow/registration/ego_motion.hpp"

#include "sceneflow/core/error.hpp"

namespace sceneflow::registration {

EgoMotion parse_ego_motion(const std::string& text, const std::string& key) {
  if (text == "none") return EgoMotion::kNone;
  if (text == "icp") return EgoMotion::kIcp;
  if (text == "poses") return EgoMotion::kPoses;
  throw core::ConfigError(key, "unknown ego motion '" + text + "' (expected none, icp or poses)");
}

std::string to_string(EgoMotion source) {
  switch (source) {
    case EgoMotion::kNone: return "none";
    case EgoMotion::kIcp: return "icp";
    case EgoMotion::kPoses: return "poses";
  }
  return "none";
}

RigidMotion estimate_ego_motion(const core::FramePair& pair, const core::Points& pos1, const core::Points& pos2,
                                const EgoMotionOptions& options) {
  return estimate_ego_motion_fit(pair, pos1, pos2, options).motion;
}

namespace {

EgoMotionEstimate register_pair(const core::Points& pos1, const PointIndex& target, const EgoMotionOptions& options) {
  EgoMotionEstimate estimate;
  if (pos1.rows() == 0 || target.size() == 0) return estimate;
  const core::Points& pos2 = target.points();
  const core::Points source =
      options.icp.voxel_size > 0 ? voxel_centroids(pos1, options.icp.voxel_size) : pos1;
  // ICP's normals of the target, for its fit and for a second start.
  SurfaceNormals normals(target, options.icp.normal_neighbours);
  estimate.motion = icp_rigid_motion(source, target, options.icp, RigidMotion(), &normals);
  estimate.fit = registration_fit(source, target, estimate.motion, options.fit, &normals);
  if (options.search.radius <= 0 || !is_poor(*estimate.fit, options.fit)) return estimate;
  RigidMotion start;
  start.translation = search_translation(pos1, pos2, options.search).translation;
  const RigidMotion found = icp_rigid_motion(source, target, options.icp, start, &normals);
  const RegistrationFit fit = registration_fit(source, target, found, options.fit, &normals);
  if (fit.inlier_share > estimate.fit->inlier_share) {
    estimate.motion = found;
    estimate.fit = fit;
    estimate.searched = true;
  }
  return estimate;
}

}  // namespace

namespace {

// The ego motion without ICP (kNone, kPoses).
EgoMotionEstimate unregistered(const core::FramePair& pair, const EgoMotionOptions& options) {
  if (options.source != EgoMotion::kPoses) return {};
  if (!pair.ego_motion) {
    throw core::Error("the pair carries no sensor poses (ego_motion), which ego motion 'poses' needs; use 'icp'");
  }
  return {RigidMotion::from_matrix(*pair.ego_motion), std::nullopt, false};
}

}  // namespace

EgoMotionEstimate estimate_ego_motion_fit(const core::FramePair& pair, const core::Points& pos1,
                                          const core::Points& pos2, const EgoMotionOptions& options) {
  if (options.source != EgoMotion::kIcp) return unregistered(pair, options);
  if (pos1.rows() == 0 || pos2.rows() == 0) return {};
  return register_pair(pos1, PointIndex(pos2), options);
}

EgoMotionEstimate estimate_ego_motion_fit(const core::FramePair& pair, const core::Points& pos1,
                                          const PointIndex& target, const EgoMotionOptions& options) {
  if (options.source != EgoMotion::kIcp) return unregistered(pair, options);
  return register_pair(pos1, target, options);
}

core::FramePair compensate(const core::FramePair& pair, const RigidMotion& ego) {
  const RigidMotion back = ego.inverse();
  core::FramePair out = pair;
  out.pos2 = back.apply(pair.pos2);
  if (pair.flow) out.flow = (back.apply(pair.pos1 + *pair.flow) - pair.pos1).eval();
  out.ego_motion = Eigen::Matrix4d::Identity();
  return out;
}

core::Points ego_flow(const core::Points& pos1, const RigidMotion& ego) { return (ego.apply(pos1) - pos1).eval(); }

core::Points compose_flow(const core::Points& pos1, const RigidMotion& ego, const core::Points& residual) {
  if (residual.rows() != pos1.rows()) throw core::Error("compose_flow: residual and points differ in length");
  return (ego_flow(pos1, ego) + residual * ego.rotation.transpose()).eval();
}

}  // namespace sceneflow::registration
