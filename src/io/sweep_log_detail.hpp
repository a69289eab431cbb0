#pragma once
// The parts of sweep_log.cpp that the Argoverse 2 reader (av2_log.cpp) provides.

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <memory>
#include <string>
#include <vector>

#include "sceneflow/core/point_cloud.hpp"
#include "sceneflow/io/sweep_log.hpp"

namespace sceneflow::io::detail {

/// One annotated cuboid at one sweep time (Argoverse 2 annotations.feather).
struct Cuboid {
  std::int32_t track = 0;             ///< 1-based index of its track_uuid in the log
  std::int32_t category = -2;         ///< Argoverse 2 category index (av2_categories.hpp); -2 when unknown
  Eigen::Vector3d size;               ///< length, width, height (m)
  Eigen::Matrix4d ego_from_box;       ///< box centre and orientation in the ego frame of that sweep
};

/// The map's ground-height raster of an Argoverse 2 log (map/<log>_ground_height_surface____<city>.npy, with its
/// map/<log>___img_Sim2_city.json): the ground height in city coordinates on a grid, where the city point (x, y)
/// falls on pixel s·(R·(x, y) + t) (column, row).
struct GroundRaster {
  std::vector<float> heights;  ///< [rows, cols], row-major; NaN where unknown
  std::int64_t rows = 0, cols = 0;
  Eigen::Matrix2d rotation = Eigen::Matrix2d::Identity();
  Eigen::Vector2d translation = Eigen::Vector2d::Zero();
  double scale = 1.0;

  /// 1 for each point (ego frame, `city_from_ego` its pose) within `threshold` of the raster's height, as the
  /// Argoverse 2 challenge defines ground (0.3 m); 0 elsewhere, off the raster included.
  std::vector<std::int32_t> ground(const core::Points& points, const Eigen::Matrix4d& city_from_ego,
                                   double threshold = 0.3) const;
};

/// The raster of `map_dir`; nullopt when the folder has no ground-height file. Throws core::FileError for a
/// malformed raster or transform.
std::optional<GroundRaster> read_ground_raster(const std::string& map_dir);

struct LogAnnotations {
  /// Cuboids by sweep timestamp (ns).
  std::map<std::int64_t, std::vector<Cuboid>> by_time;
  bool has_categories = false;  ///< the cuboids carry their "category" (else no av2_category label is made)
  bool has_cuboids = false;     ///< the log has annotations.feather
  std::optional<GroundRaster> ground;  ///< the map's ground raster, when the log has one
};

/// Every dimension of a cuboid is enlarged by this much (m) when points are assigned to it, as the Argoverse 2
/// scene-flow labels do.
inline constexpr double kCuboidExpansion = 0.2;

/// The sweeps (sorted by timestamp, with their city-from-ego poses), notes and annotations of an Argoverse 2 log.
struct Av2Index {
  std::vector<LogSweep> sweeps;
  std::vector<std::string> notes;
  std::unique_ptr<LogAnnotations> annotations;  // null when the log has neither annotations.feather nor a map raster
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
