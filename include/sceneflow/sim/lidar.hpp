#pragma once
/// Casting one instantaneous LiDAR sweep against a world snapshot. All rays of
/// a sweep leave at the same instant (no rolling shutter), so every point of a
/// sweep belongs to one sensor pose.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "sceneflow/core/point_cloud.hpp"
#include "sceneflow/sim/ray_caster.hpp"
#include "sceneflow/sim/sensor_config.hpp"
#include "sceneflow/sim/world.hpp"

namespace sceneflow::sim {

/// One sweep: the returns in scan order (see ScanOrder) and what each hit.
struct Sweep {
  core::Points points;                  ///< [N,3] float32, sensor frame at `time` (measured, with noise)
  std::vector<std::int32_t> ring;       ///< [N] beam index, 0 = highest elevation
  std::vector<std::int32_t> column;     ///< [N] azimuth index
  std::vector<std::int32_t> object;     ///< [N] index into World::objects; -1: height-field ground
  std::vector<std::int32_t> object_id;  ///< [N] World object id; 0: height-field ground
  std::vector<std::int32_t> semantic;   ///< [N] SemanticClass
  std::vector<std::int32_t> ground;     ///< [N] 1 where the ray hit the ground surface (terrain, road, sidewalk)
  std::vector<float> intensity;         ///< [N] 0..255, reflectivity times |cos(incidence)|
  std::vector<Eigen::Vector3d> surface; ///< [N] the noise-free hit point, world frame
  Eigen::Isometry3d world_from_sensor = Eigen::Isometry3d::Identity();
  double time = 0.0;

  std::int64_t size() const { return points.rows(); }
  /// The points with "intensity" and "ring" fields (nuScenes' LIDAR_TOP layout).
  core::PointCloud cloud() const;
};

/// Casts every beam x azimuth ray of `sensor` from `world_from_sensor` into
/// `snapshot` (a snapshot of `world` at `time`). Range noise and dropout draw
/// from `noise_seed` per ray, so the result does not depend on threading.
/// Uses at::parallel_for over rays. Only columns whose azimuth lies within
/// +-`azimuth_limit_deg` of the sensor's x axis are cast (180: all); the
/// others are skipped without changing any cast ray's noise.
Sweep cast_sweep(const World& world, const RayCaster& snapshot, const SensorConfig& sensor,
                 const Eigen::Isometry3d& world_from_sensor, double time, std::uint64_t noise_seed,
                 double azimuth_limit_deg = 180.0);

/// Convenience: the sensor on the ego vehicle of `world` at `time`.
Sweep cast_sweep(const World& world, const SensorConfig& sensor, double time, std::uint64_t noise_seed,
                 double azimuth_limit_deg = 180.0);

/// Azimuth (radians, atan2(y, x) in the sensor frame, in (-pi, pi]) of a column.
double column_azimuth(int column, double azimuth_step_deg);

/// Unit direction of ray (beam, column) in the sensor frame.
Eigen::Vector3d beam_direction(double elevation_deg, int column, double azimuth_step_deg);

}  // namespace sceneflow::sim
