#pragma once
/// A spinning multi-beam LiDAR: beam elevations, azimuth resolution, mounting,
/// range limits and noise.

#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

namespace sceneflow::sim {

/// Order in which a sweep's points are stored.
/// kBeamMajor: all of beam 0 (highest elevation) by azimuth, then beam 1, ...
/// kAzimuthMajor: firing order, one column (all beams, top first) per azimuth step.
/// Azimuths run clockwise seen from above (as a Velodyne spins), starting behind
/// the sensor: azimuth_k = pi - k * step, with atan2(y, x) convention.
enum class ScanOrder { kBeamMajor, kAzimuthMajor };

/// "beam-major" | "azimuth-major"; throws core::ConfigError(key, ...) otherwise.
ScanOrder parse_scan_order(const std::string& text, const std::string& key = "sensor.scan_order");
std::string to_string(ScanOrder order);

struct SensorConfig {
  std::string name = "custom";
  /// Beam elevations in degrees, highest first. Empty: `beams` beams spread
  /// uniformly from elevation_max_deg down to elevation_min_deg.
  std::vector<double> elevations_deg;
  int beams = 64;
  double elevation_max_deg = 2.0;
  double elevation_min_deg = -24.9;
  double azimuth_step_deg = 0.1728;
  double rate_hz = 10.0;        ///< rotation rate; the natural pair spacing is 1/rate
  double mount_height_m = 1.73; ///< sensor origin above the ground under the vehicle
  double min_range_m = 1.0;     ///< closer returns (the vehicle itself) are dropped
  double max_range_m = 120.0;
  double range_noise_m = 0.02;  ///< standard deviation of Gaussian range noise
  double dropout = 0.03;        ///< probability that a return is lost
  ScanOrder scan_order = ScanOrder::kBeamMajor;
  /// false: every ray of a sweep leaves at the sweep's time (a motion-compensated sweep, as Argoverse 2 and
  /// nuScenes ship them). true: a rolling shutter, as raw KITTI sweeps are: column c of C fires at
  /// time + (c / C - 0.5) / rate_hz (the sweep starts and ends behind the sensor, centred on its time), with
  /// the sensor and every moving object where they are at that instant, and each point is stored in the sensor
  /// frame of its own firing time.
  bool rolling_shutter = false;

  /// Elevations actually used (explicit list or the uniform spread), degrees, highest first.
  std::vector<double> beam_elevations_deg() const;
  int beam_count() const;
  /// Azimuth steps per revolution: round(360 / azimuth_step_deg).
  int columns() const;
  std::int64_t rays_per_sweep() const { return static_cast<std::int64_t>(beam_count()) * columns(); }

  /// Reads keys over the current values. "preset": "hdl64" | "hdl32" starts
  /// from that preset; other keys override it. Unknown keys throw.
  void apply_json(const nlohmann::json& json, const std::string& prefix = "sensor.");
  static SensorConfig from_json(const nlohmann::json& json, const std::string& prefix = "sensor.");
  nlohmann::json to_json() const;
  /// Throws core::ConfigError for zero beams, non-positive steps or ranges, ...
  void validate(const std::string& prefix = "sensor.") const;
};

/// "hdl64": KITTI's Velodyne HDL-64E (64 beams in two blocks, +2.0 to -24.9 deg,
/// 10 Hz, 0.1728 deg steps, 1.73 m). "hdl32": nuScenes' HDL-32E (32 beams,
/// +10.67 to -30.67 deg, 20 Hz, 0.33 deg, 1.84 m). Throws core::ConfigError
/// ("sensor.preset") for anything else.
SensorConfig lidar_preset(const std::string& name);

}  // namespace sceneflow::sim
