#pragma once
/// Pre-processing of clouds and pairs: ground removal, cropping, subsampling,
/// centring. Selection functions return indices into the input (in input
/// order unless stated) so that positions, fields, flow and labels stay aligned
/// through core::select_points.

#include <Eigen/Core>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "sceneflow/core/point_cloud.hpp"

namespace sceneflow::data {

using core::Points;
using Indices = std::vector<std::int64_t>;

/// Indices of points with z > z_threshold (the paper's height-threshold ground
/// removal; a sensor mounted 1.73 m high sees flat ground near z = -1.73).
Indices above_height(const Points& points, float z_threshold);

/// A plane n·p + d = 0 with unit normal n pointing up (n.z() > 0).
struct Plane {
  Eigen::Vector3f normal{0.f, 0.f, 1.f};
  float offset = 0.f;
  /// Signed distance of p above the plane.
  float distance(const Eigen::Vector3f& p) const { return normal.dot(p) + offset; }
};

struct RansacOptions {
  float inlier_distance = 0.15f;  ///< metres from the plane counted as ground
  int iterations = 200;
  float max_tilt_degrees = 15.f;  ///< candidate planes steeper than this are rejected
  /// Only points below this height are plane candidates (keeps walls and roofs out).
  float candidate_max_z = 0.f;
  std::uint64_t seed = 0;
};

/// Fits the dominant near-horizontal plane by RANSAC followed by a
/// least-squares refit on its inliers. Throws core::Error with fewer than 3
/// candidate points or when no plane within the tilt limit is found.
Plane fit_ground_plane(const Points& points, const RansacOptions& options = {});

/// Indices of points farther than `inlier_distance` above `plane` (or below it
/// by more than that: pits are not ground either).
Indices off_plane(const Points& points, const Plane& plane, float inlier_distance);

/// Indices of points whose horizontal range sqrt(x^2 + y^2) lies in [min_range, max_range].
Indices within_range(const Points& points, float min_range, float max_range);

/// Indices of points whose azimuth atan2(y, x) lies within ±fov_deg/2 of the +x axis (the forward direction of
/// the sensor frame, e.g. a front camera's horizontal field of view). fov_deg >= 360 keeps every point.
/// Throws core::Error unless fov_deg > 0.
Indices within_azimuth(const Points& points, double fov_deg);

/// Indices of points inside the axis-aligned box [lower, upper] (inclusive).
Indices within_box(const Points& points, const Eigen::Vector3f& lower, const Eigen::Vector3f& upper);

/// n indices drawn uniformly without replacement from [0, size), in random
/// order. When n > size: every index once (random order) followed by n - size
/// indices drawn with replacement, as the FlowNet3D loaders pad short clouds.
/// Throws core::Error when size == 0 and n > 0.
Indices random_subsample(std::int64_t size, std::int64_t n, std::mt19937_64& rng);

/// Farthest point sampling of n indices starting from index `start`; each next
/// point maximises its distance to the chosen set (ties: lowest index). When
/// n > size the full FPS order of all points is repeated cyclically.
/// Throws core::Error when the cloud is empty and n > 0.
Indices farthest_point_subsample(const Points& points, std::int64_t n, std::int64_t start = 0);

/// The n points nearest to `centre` (Euclidean, ties: lower index), in index order: a local patch at the
/// cloud's own density. When n >= size every index once, then repeated cyclically up to n.
/// Throws core::Error when the cloud is empty and n > 0.
Indices nearest_indices(const Points& points, const Eigen::Vector3f& centre, std::int64_t n);

/// Mean of the points (zero for an empty cloud).
Eigen::Vector3f centroid(const Points& points);

/// Adds `offset` to every point.
void translate(Points& points, const Eigen::Vector3f& offset);

/// How ground points are found.
enum class GroundRemoval {
  kNone,
  kHeight,  ///< z <= height_threshold is ground
  kRansac,  ///< within RansacOptions::inlier_distance of the fitted plane
  kLabels,  ///< the pair's "ground" labels (frame 1: labels, frame 2: labels2)
};

/// Parses "none", "height", "ransac", "labels"; throws core::ConfigError naming `key`.
GroundRemoval parse_ground_removal(const std::string& text, const std::string& key = "ground_removal");
std::string to_string(GroundRemoval method);

struct GroundRemovalOptions {
  GroundRemoval method = GroundRemoval::kHeight;
  float height_threshold = -1.4f;  ///< sensor-frame z; the paper's manually tuned threshold
  RansacOptions ransac;
};

/// Indices of the non-ground points of one cloud, ascending and each once. kLabels needs `ground_labels`
/// (one per point, non-zero = ground); throws core::Error when it is missing
/// or of the wrong length.
Indices non_ground(const Points& points, const GroundRemovalOptions& options,
                   const std::vector<std::int32_t>* ground_labels = nullptr);

/// The "ground" labels among one frame's labels (core::FramePair::labels or labels2), or nullptr: the
/// `ground_labels` argument of non_ground.
const std::vector<std::int32_t>* ground_labels(const std::map<std::string, std::vector<std::int32_t>>& labels);

/// Removes ground points from both frames of a pair (flow and labels follow).
core::FramePair remove_ground(const core::FramePair& pair, const GroundRemovalOptions& options);

/// Removes ground points from a single cloud (fields follow).
core::PointCloud remove_ground(const core::PointCloud& cloud, const GroundRemovalOptions& options);

}  // namespace sceneflow::data
