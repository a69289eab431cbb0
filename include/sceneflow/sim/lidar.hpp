#pragma once
/// Casting one LiDAR sweep against the world. An instantaneous sweep (the default) has all its rays leave at
/// the sweep's time, so every point belongs to one sensor pose. With SensorConfig::rolling_shutter each column
/// fires at its own time (column_time), from the sensor's pose at that time, into the world as it is then.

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
  std::vector<std::int32_t> part;       ///< [N] which of the object's shapes was hit; -1: height-field ground
  std::vector<std::int32_t> object_id;  ///< [N] World object id; 0: height-field ground
  std::vector<std::int32_t> semantic;   ///< [N] SemanticClass
  std::vector<std::int32_t> ground;     ///< [N] 1 where the ray hit the ground surface (terrain, road, sidewalk)
  std::vector<float> intensity;         ///< [N] 0..255, reflectivity times |cos(incidence)|
  std::vector<Eigen::Vector3d> surface; ///< [N] the noise-free hit point, world frame
  std::vector<double> point_time;       ///< [N] s, when each point's ray fired (`time` unless rolling shutter)
  Eigen::Isometry3d world_from_sensor = Eigen::Isometry3d::Identity();  ///< the sensor at `time`
  double time = 0.0;
  /// Rolling shutter: the sensor's pose at each column's firing time, indexed by `column` (points are in the
  /// sensor frame of their own column); empty for an instantaneous sweep.
  std::vector<Eigen::Isometry3d> column_world_from_sensor;

  /// world_from_sensor of the frame point i is stored in.
  const Eigen::Isometry3d& sensor_pose_of(std::size_t i) const {
    return column_world_from_sensor.empty() ? world_from_sensor
                                            : column_world_from_sensor[static_cast<std::size_t>(column[i])];
  }

  std::int64_t size() const { return points.rows(); }
  /// The points with "intensity" and "ring" fields (nuScenes' LIDAR_TOP layout).
  core::PointCloud cloud() const;
};

/// When column `column` of a sweep at `time` fires: `time` itself for an instantaneous sweep, else
/// time + (column / columns - 0.5) / rate_hz: the sweep is centred on `time`, and the fraction column / columns
/// is what registration::azimuth_times reads off the point's azimuth.
double column_time(int column, const SensorConfig& sensor, double time);

/// Casts every beam x azimuth ray of `sensor` from `world_from_sensor` into
/// `snapshot` (a snapshot of `world` at `time`). With a rolling shutter, each column casts instead from
/// world.sensor_pose at its own time, into the static world and the moving objects placed at that time
/// (`snapshot` is not used; `world_from_sensor` is kept as the sweep's pose at `time`). Range noise and dropout draw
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
