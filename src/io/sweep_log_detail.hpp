#pragma once
// The parts of sweep_log.cpp that the Argoverse 2 reader (av2_log.cpp) provides.

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "sceneflow/core/point_cloud.hpp"
#include "sceneflow/io/sweep_log.hpp"

namespace sceneflow::io::detail {

/// One annotated cuboid at one sweep time (Argoverse 2 annotations.feather).
struct Cuboid {
  std::int32_t track = 0;             ///< 1-based index of its track_uuid in the log
  Eigen::Vector3d size;               ///< length, width, height (m)
  Eigen::Matrix4d ego_from_box;       ///< box centre and orientation in the ego frame of that sweep
};

struct LogAnnotations {
  /// Cuboids by sweep timestamp (ns).
  std::map<std::int64_t, std::vector<Cuboid>> by_time;
};

/// Every dimension of a cuboid is enlarged by this much (m) when points are assigned to it, as the Argoverse 2
/// scene-flow labels do.
inline constexpr double kCuboidExpansion = 0.2;

/// The sweeps (sorted by timestamp, with their city-from-ego poses), notes and annotations of an Argoverse 2 log.
struct Av2Index {
  std::vector<LogSweep> sweeps;
  std::vector<std::string> notes;
  std::unique_ptr<LogAnnotations> annotations;  // null when the log has no annotations.feather
};
Av2Index read_av2_index(const std::string& directory);

/// An Argoverse 2 sweep (.feather with x, y, z, intensity, laser_number, offset_ns columns).
core::PointCloud read_av2_sweep(const std::string& path, const ReadOptions& options);

/// Ground-truth flow of `pair` (pos1 at t1, ego motion set) from the cuboids at t1 and t2: a point inside a
/// cuboid moves with its track (invalid where the track is missing at t2), every other point with the ego motion.
void label_from_cuboids(const LogAnnotations& annotations, std::int64_t t1, std::int64_t t2, core::FramePair& pair);

/// True for an existing regular file (errors read as false).
inline bool is_file(const std::filesystem::path& p) {
  std::error_code ec;
  return std::filesystem::is_regular_file(p, ec);
}

/// The inverse of a rigid transform [R t; 0 1]: [Rᵀ −Rᵀt; 0 1].
Eigen::Matrix4d inverse_rigid(const Eigen::Matrix4d& m);

/// A rigid transform from a unit quaternion (w, x, y, z; normalised here) and a translation.
Eigen::Matrix4d rigid_from_quaternion(double qw, double qx, double qy, double qz, double tx, double ty, double tz);

}  // namespace sceneflow::io::detail
