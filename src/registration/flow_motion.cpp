#include "sceneflow/registration/flow_motion.hpp"

#include <algorithm>
#include <cmath>

#include "sceneflow/core/error.hpp"
#include "sceneflow/registration/point_index.hpp"

namespace sceneflow::registration {

namespace {

void check_sizes(const core::Points& pos1, const core::Points& flow) {
  if (pos1.rows() != flow.rows()) throw core::Error("rigid motion of a flow: points and flow differ in length");
}

// agreement_with, given frame 1 moved by the flow and the index over it.
FlowMotion agreement(const core::Points& pos1, const PointIndex& surfaces, const RigidMotion& motion,
                     const FlowMotionOptions& options) {
  const core::Points& moved = surfaces.points();
  const core::Points rigid = motion.apply(pos1);
  FlowMotion out;
  out.motion = motion;
  out.agrees.assign(static_cast<std::size_t>(pos1.rows()), 0);
  const float surface2 = options.surface_distance * options.surface_distance;
  for (Eigen::Index i = 0; i < pos1.rows(); ++i) {
    const float query[3] = {rigid(i, 0), rigid(i, 1), rigid(i, 2)};
    out.agrees[static_cast<std::size_t>(i)] =
        surfaces.nearest(query).dist2 <= surface2 && (rigid.row(i) - moved.row(i)).norm() <= options.flow_distance;
  }
  return out;
}

}  // namespace

FlowMotion rigid_motion_of_flow(const core::Points& pos1, const core::Points& flow, const FlowMotionOptions& options) {
  check_sizes(pos1, flow);
  const core::Points moved = pos1 + flow;
  const RobustFit start = fit_rigid_motion_robust(pos1, moved, options.start);
  if (pos1.rows() < 3) return {start.motion, std::vector<std::uint8_t>(static_cast<std::size_t>(pos1.rows()), 1)};
  const PointIndex surfaces(moved);
  // A flow that one rigid motion explains to the millimetre for most points needs no registration, which onto
  // voxel centroids is not exact.
  std::vector<float> residual(static_cast<std::size_t>(pos1.rows()));
  const core::Points start_moved = start.motion.apply(pos1);
  for (Eigen::Index i = 0; i < pos1.rows(); ++i) {
    residual[static_cast<std::size_t>(i)] = (start_moved.row(i) - moved.row(i)).norm();
  }
  const auto mid = residual.begin() + static_cast<std::ptrdiff_t>(residual.size() / 2);
  std::nth_element(residual.begin(), mid, residual.end());
  if (*mid <= options.rigid_tolerance) return agreement(pos1, surfaces, start.motion, options);
  // ICP of frame 1 already moved by the start, one point per voxel, from the identity.
  const core::Points source =
      options.icp.voxel_size > 0 ? voxel_centroids(start_moved, options.icp.voxel_size) : start_moved;
  const RigidMotion rest = icp_rigid_motion(source, surfaces, options.icp, RigidMotion());
  RigidMotion registered;
  registered.rotation = rest.rotation * start.motion.rotation;
  registered.translation = rest.rotation * start.motion.translation + rest.translation;
  return agreement(pos1, surfaces, registered, options);
}

FlowMotion agreement_with(const core::Points& pos1, const core::Points& flow, const RigidMotion& motion,
                          const FlowMotionOptions& options) {
  check_sizes(pos1, flow);
  if (pos1.rows() == 0) return {motion, {}};
  return agreement(pos1, PointIndex(pos1 + flow), motion, options);
}

}  // namespace sceneflow::registration
