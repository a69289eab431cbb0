#pragma once
/// How well a rigid motion registers one sweep onto another, so that a wrong ego motion is never silent: the share
/// of the registered points that land on the other sweep, how far they land, and how well the surfaces they land
/// on pin the motion down along each direction (a straight tunnel or a wall-lined road does not pin it along its
/// axis, and ICP then slides).

#include <Eigen/Core>
#include <cstdint>
#include <string>

#include "sceneflow/core/point_cloud.hpp"
#include "sceneflow/registration/point_index.hpp"
#include "sceneflow/registration/rigid_motion.hpp"

namespace sceneflow::registration {

struct RegistrationFit {
  std::int64_t source_points = 0;  ///< the points that were registered (after any voxel downsampling)
  /// Share of them within the inlier distance of the target under the motion, in [0, 1].
  double inlier_share = 0;
  double rmse = 0;  ///< m, root mean square distance of the inliers to their nearest target points
  /// How the inliers' target surface normals n constrain a translation along the sensor's x, y and z axes: the
  /// diagonal of the mean of n·nᵀ (each in [0, 1], summing to 1); `weakest` is its smallest eigenvalue, the
  /// constraint along the direction the surfaces pin down least (0: a direction the fit cannot see).
  Eigen::Vector3d constraint = Eigen::Vector3d::Zero();
  double weakest = 0;
};

struct FitQualityOptions {
  double inlier_distance = 0.3;  ///< m: a registered point within this of the target counts as an inlier
  int normal_neighbours = 12;    ///< target points a surface normal is fitted to
  /// At most this many registered points are measured, a fixed-seed random subset (subsample.hpp; 0: all).
  std::int64_t max_points = 20000;
  /// A fit is poor below this inlier share: a right ego motion puts most of the static world onto itself, a wrong
  /// one only the surfaces that slide along themselves. Calibrated in docs/eval.md ("Ego-motion fit quality").
  double min_inlier_share = 0.65;
  /// ...or below this constraint along the sensor's x or y axis (the directions the sensor moves in).
  double min_horizontal_constraint = 0.1;
};

/// The fit of `motion` taking `source` [N,3] onto the indexed target. All zeros for an empty source or target.
/// The target's normals come from `normals` where it is given for this index and options.normal_neighbours (e.g.
/// the ones ICP fitted on its way to `motion`), else from a cache of its own.
RegistrationFit registration_fit(const core::Points& source, const PointIndex& target, const RigidMotion& motion,
                                 const FitQualityOptions& options = {}, SurfaceNormals* normals = nullptr);

/// Whether `fit` is poor under the thresholds of `options`; `why` (if given) gets a short reason ("12 % inliers").
bool is_poor(const RegistrationFit& fit, const FitQualityOptions& options = {}, std::string* why = nullptr);

}  // namespace sceneflow::registration
