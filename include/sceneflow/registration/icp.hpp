#pragma once
/// Point-to-point ICP (Besl & McKay): the best single rigid motion between two sweeps, the "ego-motion only"
/// baseline of scene-flow evaluation and the `icp` ego-motion stage of inference and training.

#include "sceneflow/core/point_cloud.hpp"
#include "sceneflow/registration/point_index.hpp"
#include "sceneflow/registration/rigid_motion.hpp"

namespace sceneflow::registration {

struct IcpOptions {
  int max_iterations = 60;
  /// Correspondences farther apart than the current limit are ignored. The limit starts at
  /// initial_distance and shrinks by `shrink` per iteration down to final_distance, so that large initial
  /// offsets are caught and moving objects end up excluded from the fit.
  double initial_distance = 2.0;
  double final_distance = 0.3;
  double shrink = 0.85;
  /// Stop once the limit is final and an update moves no source point by more than this (m).
  double tolerance = 1e-5;
};

/// Rigid motion T with T·source ≈ target, from the identity: nearest target point of each moved source
/// point (kd-tree), pairs within the limit, Kabsch fit (fit_rigid_motion) of source onto the matched
/// target points, repeated. source [N,3], target [M,3]; returns the identity when either is empty or fewer
/// than 3 pairs fall within the limit.
RigidMotion icp_rigid_motion(const core::Points& source, const core::Points& target, const IcpOptions& options = {});

/// The same from `initial` instead of the identity, against an index of the target built once (the cluster
/// refinement registers many small sources into one frame).
RigidMotion icp_rigid_motion(const core::Points& source, const PointIndex& target, const IcpOptions& options,
                             const RigidMotion& initial);

}  // namespace sceneflow::registration
