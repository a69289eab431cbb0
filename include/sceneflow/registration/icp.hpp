#pragma once
/// ICP: the best single rigid motion between two sweeps, the "ego-motion only" baseline of scene-flow
/// evaluation and the `icp` ego-motion stage of inference and training. Point-to-point (Besl & McKay) or
/// point-to-plane (Chen & Medioni).

#include <string>

#include "sceneflow/core/point_cloud.hpp"
#include "sceneflow/registration/point_index.hpp"
#include "sceneflow/registration/rigid_motion.hpp"

namespace sceneflow::registration {

/// What a matched pair (moved source point p, nearest target point q) contributes to the fit.
enum class IcpMetric {
  /// ‖p − q‖², solved in closed form (Kabsch). Two sweeps never sample a surface at the same places, so on
  /// sparse LiDAR rings the nearest point is offset along the surface and biases the fit.
  kPointToPoint,
  /// (n·(p − q))² with n the normal of the target's surface at q (PCA of its nearest target points), solved
  /// linearised (Gauss-Newton) with robust weights, from the point-to-point answer and at the final limit; a
  /// pair slides freely along the surface, so resampling does not bias it. Pairs whose target neighbourhood
  /// is not a surface (a line of one ring, foliage) count point-to-point.
  kPointToPlane,
};

/// "point-to-point" | "point-to-plane"; throws core::ConfigError naming `key`.
IcpMetric parse_icp_metric(const std::string& text, const std::string& key = "icp_metric");
std::string to_string(IcpMetric metric);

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
  IcpMetric metric = IcpMetric::kPointToPlane;
  /// Point-to-plane: a target normal is fitted to this many nearest target points.
  int normal_neighbours = 12;
  /// Point-to-plane: scale σ (m) of the Geman-McClure weights σ⁴/(σ² + r²)² of the residuals r, so that
  /// moving objects and mismatches stop pulling; 0 weighs every pair within the limit alike.
  double robust_scale = 0.05;
  /// Register one point per cubic voxel of this side (m) of the source, the centroid of its points (0: every
  /// point). A sweep samples near surfaces far more densely than far ones, so a van beside the sensor or a
  /// large moving car can hold most of the points and pull ICP onto its own motion; per voxel, every surface
  /// weighs by its area. (A polish on every point afterwards undoes it: a dense surface that slides along
  /// itself is within any final distance.) Only the identity-start overload below (the ego motion) applies it.
  double voxel_size = 0.0;
};

/// The centroid of the points of each cubic voxel of side `size` (m), in the order of the voxels' first points:
/// what IcpOptions::voxel_size registers.
core::Points voxel_centroids(const core::Points& points, double size);

/// Rigid motion T with T·source ≈ target, from the identity: nearest target point of each moved source
/// point (kd-tree), pairs within the limit, a fit of source onto the matched target points under
/// `options.metric`, repeated. source [N,3], target [M,3]; returns the identity when either is empty or fewer
/// than 3 pairs fall within the limit.
RigidMotion icp_rigid_motion(const core::Points& source, const core::Points& target, const IcpOptions& options = {});

/// The same from `initial` instead of the identity, against an index of the target built once (the cluster
/// refinement registers many small sources into one frame). Point-to-plane fits its normals into `normals` where
/// it is given for this very index and options.normal_neighbours (else into a cache of its own), so that a caller
/// who measures the fit afterwards (registration_fit) finds them fitted.
RigidMotion icp_rigid_motion(const core::Points& source, const PointIndex& target, const IcpOptions& options,
                             const RigidMotion& initial, SurfaceNormals* normals = nullptr);

}  // namespace sceneflow::registration
