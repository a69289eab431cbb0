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
  switch (options.source) {
    case EgoMotion::kNone:
      return {};
    case EgoMotion::kIcp:
      return icp_rigid_motion(pos1, pos2, options.icp);
    case EgoMotion::kPoses:
      if (!pair.ego_motion) {
        throw core::Error("the pair carries no sensor poses (ego_motion), which ego motion 'poses' needs; use 'icp'");
      }
      return RigidMotion::from_matrix(*pair.ego_motion);
  }
  return {};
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
