#pragma once
/// A rigid motion of 3D points and its least-squares fit (Kabsch): the currency of ego-motion estimation.

#include <Eigen/Core>
#include <cstdint>
#include <vector>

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

/// How fit_rigid_motion_robust tells the rigid majority from the rest.
struct RobustFitOptions {
  float median_factor = 3.0f;  ///< inliers lie within this multiple of the median residual (0: min_threshold)...
  float min_threshold = 0.1f;  ///< ...but never closer than this (m)...
  float max_threshold = 1.0f;  ///< ...nor farther than this (m)
  int max_rounds = 20;         ///< refits at most; it stops earlier once the inliers no longer change
};

struct RobustFit {
  RigidMotion motion;
  std::vector<std::uint8_t> inlier;  ///< [N] 1 for the points the final motion was fitted to
};

/// The rigid motion most of the points share: `to` ≈ R·`from` + t for the majority, the rest (points that move
/// otherwise, or whose `to` is wrong) left out. Kabsch on every point, then refits on the points within
/// clamp(median_factor × median residual, min_threshold, max_threshold) of the last fit until that set is stable.
/// Residuals are distances, so the majority must move alike to within the threshold. Throws core::Error when
/// the counts differ; fewer than 3 points give fit_rigid_motion's answer with every point an inlier.
RobustFit fit_rigid_motion_robust(const core::Points& from, const core::Points& to,
                                  const RobustFitOptions& options = {});

}  // namespace sceneflow::registration
