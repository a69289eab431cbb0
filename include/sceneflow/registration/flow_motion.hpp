#pragma once
/// The sensor's motion read off a scene-flow estimate, without the second frame: the rigid motion most of the
/// flow agrees on. A flow network that sees a patch of a sweep knows the motion across each surface (a wall's
/// normal) far better than along it, where nothing in the patch pins it down; so the fit is made against the
/// surfaces of frame 1 moved by the flow, along which a point may slide, as ICP registers a sweep.

#include <cstdint>
#include <vector>

#include "sceneflow/core/point_cloud.hpp"
#include "sceneflow/registration/icp.hpp"
#include "sceneflow/registration/rigid_motion.hpp"

namespace sceneflow::registration {

struct FlowMotionOptions {
  /// The robust fit to the flow vectors themselves, which starts the registration.
  RobustFitOptions start;
  /// Frame 1 (one point per voxel of icp.voxel_size) registered onto frame 1 moved by the flow, from `start`'s
  /// answer. Point-to-plane by default, as for the ego motion.
  IcpOptions icp = [] {
    IcpOptions o;
    o.initial_distance = 1.0;
    o.voxel_size = 0.3;
    return o;
  }();
  /// A point agrees with the motion when the motion takes it within surface_distance of the moved cloud (its
  /// nearest moved point) and within flow_distance of where its own flow takes it (m).
  float surface_distance = 0.2f;
  float flow_distance = 1.0f;
  /// A flow that `start` explains to within this (m) for at least half of the points is rigid already: its motion
  /// is taken as it is, without the registration (which, onto voxel centroids, is not exact).
  float rigid_tolerance = 1e-3f;
};

struct FlowMotion {
  RigidMotion motion;
  std::vector<std::uint8_t> agrees;  ///< [N] 1 where the point's flow agrees with the motion
};

/// The rigid motion T that the flow `flow` [N,3] of `pos1` [N,3] carries for most points, and which points agree
/// with it (FlowMotionOptions). Fewer than 3 points give fit_rigid_motion's answer, every point agreeing. Throws
/// core::Error when the sizes differ.
FlowMotion rigid_motion_of_flow(const core::Points& pos1, const core::Points& flow,
                                const FlowMotionOptions& options = {});

/// Which points' flow agrees with a given `motion` (as in FlowMotionOptions), e.g. an ego motion known otherwise.
/// Throws core::Error when the sizes differ.
FlowMotion agreement_with(const core::Points& pos1, const core::Points& flow, const RigidMotion& motion,
                          const FlowMotionOptions& options = {});

}  // namespace sceneflow::registration
