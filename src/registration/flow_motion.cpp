#include "sceneflow/registration/flow_motion.hpp"

#include <algorithm>
#include <cmath>

#include "sceneflow/core/error.hpp"
#include "sceneflow/registration/point_index.hpp"

namespace sceneflow::registration {

FlowMotion rigid_motion_of_flow(const core::Points& pos1, const core::Points& flow, const FlowMotionOptions& options) {
  if (pos1.rows() != flow.rows()) throw core::Error("rigid motion of a flow: points and flow differ in length");
  const core::Points moved = pos1 + flow;
  FlowMotion out;
  const RobustFit start = fit_rigid_motion_robust(pos1, moved, options.start);
  out.motion = start.motion;
  out.agrees.assign(static_cast<std::size_t>(pos1.rows()), 1);
  out.agreeing = pos1.rows();
  if (pos1.rows() < 3) return out;
  // A flow that one rigid motion explains to the millimetre for most points needs no registration, which onto
  // voxel centroids is not exact.
  std::vector<float> residual(static_cast<std::size_t>(pos1.rows()));
  const core::Points start_moved = start.motion.apply(pos1);
  for (Eigen::Index i = 0; i < pos1.rows(); ++i) {
    residual[static_cast<std::size_t>(i)] = (start_moved.row(i) - moved.row(i)).norm();
  }
  const auto mid = residual.begin() + static_cast<std::ptrdiff_t>(residual.size() / 2);
  std::nth_element(residual.begin(), mid, residual.end());
  if (*mid <= options.rigid_tolerance) return agreement_with(pos1, flow, start.motion, options);
  // ICP from the identity of frame 1 already moved by the start: the overload that registers one point per voxel.
  const RigidMotion rest = icp_rigid_motion(start_moved, moved, options.icp);
  RigidMotion registered;
  registered.rotation = rest.rotation * start.motion.rotation;
  registered.translation = rest.rotation * start.motion.translation + rest.translation;
  return agreement_with(pos1, flow, registered, options);
}

FlowMotion agreement_with(const core::Points& pos1, const core::Points& flow, const RigidMotion& motion,
                          const FlowMotionOptions& options) {
  if (pos1.rows() != flow.rows()) throw core::Error("rigid motion of a flow: points and flow differ in length");
  const core::Points moved = pos1 + flow;
  const core::Points rigid = motion.apply(pos1);
  FlowMotion out;
  out.motion = motion;
  out.agrees.assign(static_cast<std::size_t>(pos1.rows()), 0);
  if (pos1.rows() == 0) return out;
  const PointIndex surfaces(moved);
  const float surface2 = options.surface_distance * options.surface_distance;
  for (Eigen::Index i = 0; i < pos1.rows(); ++i) {
    const float query[3] = {rigid(i, 0), rigid(i, 1), rigid(i, 2)};
    const bool agrees =
        surfaces.nearest(query).dist2 <= surface2 && (rigid.row(i) - moved.row(i)).norm() <= options.flow_distance;
    out.agrees[static_cast<std::size_t>(i)] = agrees ? 1 : 0;
    out.agreeing += agrees ? 1 : 0;
  }
  return out;
}

}  // namespace sceneflow::registration
