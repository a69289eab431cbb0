#pragma once
/// A rigid motion of 3D points and its least-squares fit (Kabsch): the currency of ego-motion estimation.

#include <Eigen/Core>

#include "sceneflow/core/point_cloud.hpp"

namespace sceneflow::registration {

/// x ↦ R·x + t. The identity by default.
struct RigidMotion {
  Eigen::Matrix3f rotation = Eigen::Matrix3f::Identity();
  Eigen::Vector3f translation = Eigen::Vector3f::Zero();

  /// R·p + t for every row of `points` [N,3].
  core::Points apply(const core::Points& points) const;
  /// The motion that undoes this one: x ↦ Rᵀ·(x − t).
  RigidMotion inverse() const;
  /// The 4x4 homogeneous matrix [R t; 0 1].
  Eigen::Matrix4d matrix() const;
  /// From a 4x4 homogeneous matrix; the rotation block is taken as given (callers validate it).
  static RigidMotion from_matrix(const Eigen::Matrix4d& m);
};

/// Least-squares rigid motion (Kabsch) taking `from` onto `to`, both [N,3]: to ≈ R·from + t. N ≥ 3 and not
/// collinear for a unique answer; fewer points give the pure translation of their means. Throws core::Error
/// when the counts differ.
RigidMotion fit_rigid_motion(const core::Points& from, const core::Points& to);

}  // namespace sceneflow::registration
