#include "sceneflow/sim/sensor_config.hpp"

#include <cmath>
#include <fmt/core.h>
#include <nlohmann/json.hpp>

#include "json_fields.hpp"

namespace sceneflow::sim {

ScanOrder parse_scan_order(const std::string& text, const std::string& key) {
  if (text == "beam-major") return ScanOrder::kBeamMajor;
  if (text == "azimuth-major") return ScanOrder::kAzimuthMajor;
  throw core::ConfigError(key, "expected beam-major or azimuth-major, got '" + text + "'");
}

std::string to_string(ScanOrder order) { return order == ScanOrder::kBeamMajor ? "beam-major" : "azimuth-major"; }

std::vector<double> SensorConfig::beam_elevations_deg() const {
  if (!elevations_deg.empty()) return elevations_deg;
  std::vector<double> e(static_cast<std::size_t>(std::max(beams, 0)));
  for (int b = 0; b < beams; ++b) {
    e[static_cast<std::size_t>(b)] =
        beams == 1 ? elevation_max_deg
                   : elevation_max_deg + (elevation_min_deg - elevation_max_deg) * b / (beams - 1.0);
  }
  return e;
}

int SensorConfig::beam_count() const {
  return elevations_deg.empty() ? beams : static_cast<int>(elevations_deg.size());
}

int SensorConfig::columns() const {
  if (!(azimuth_step_deg > 0)) return 0;
  return std::max(1, static_cast<int>(std::lround(360.0 / azimuth_step_deg)));
}

SensorConfig lidar_preset(const std::string& name) {
  SensorConfig c;
  if (name == "hdl64") {
    c.name = "hdl64";
    // HDL-64E: an upper block of 32 lasers at ~1/3 deg spacing and a lower
    // block of 32 at ~1/2 deg, together +2.0 to -24.9 deg.
    // Rounded to 1e-3 deg so that configs list them readably.
    auto milli = [](double deg) { return std::round(deg * 1000.0) / 1000.0; };
    for (int b = 0; b < 32; ++b) c.elevations_deg.push_back(milli(2.0 - b * (10.33 / 31.0)));
    for (int b = 0; b < 32; ++b) c.elevations_deg.push_back(milli(-8.87 - b * ((24.9 - 8.87) / 31.0)));
    c.beams = 64;
    c.elevation_max_deg = 2.0;
    c.elevation_min_deg = -24.9;
    c.azimuth_step_deg = 0.1728;
    c.rate_hz = 10.0;
    c.mount_height_m = 1.73;
    c.min_range_m = 2.5;  // returns from the ego car's roof and bonnet are filtered out
    c.max_range_m = 120.0;
    c.range_noise_m = 0.02;
    c.dropout = 0.03;
    c.scan_order = ScanOrder::kBeamMajor;  // KITTI's .bin files hold one ring after another
    return c;
  }
  if (name == "hdl32") {
    c.name = "hdl32";
    c.elevations_deg.clear();
    c.beams = 32;
    c.elevation_max_deg = 10.67;
    c.elevation_min_deg = -30.67;
    c.azimuth_step_deg = 0.33;
    c.rate_hz = 20.0;
    c.mount_height_m = 1.84;
    c.min_range_m = 1.5;
    c.max_range_m = 80.0;
    c.range_noise_m = 0.02;
    c.dropout = 0.03;
    c.scan_order = ScanOrder::kAzimuthMajor;  // nuScenes sweeps are stored in firing order
    return c;
  }
  throw core::ConfigError("sensor.preset", "unknown LiDAR preset '" + name + "' (expected hdl64 or hdl32)");
}

void SensorConfig::apply_json(const nlohmann::json& json, const std::string& prefix) {
  detail::JsonFields f(json, prefix);
  std::string preset;
  f.read("preset", preset);
  if (!preset.empty()) {
    try {
      *this = lidar_preset(preset);
    } catch (const core::ConfigError& e) {
      throw core::ConfigError(prefix + "preset", e.reason());
    }
  }
  f.read("name", name);
  const bool explicit_beams = f.has("beams") || f.has("elevation_max_deg") || f.has("elevation_min_deg");
  f.read("beams", beams);
  f.read("elevation_max_deg", elevation_max_deg);
  f.read("elevation_min_deg", elevation_min_deg);
  // A uniform spread given explicitly replaces a preset's measured elevations.
  if (explicit_beams && !f.has("elevations_deg")) elevations_deg.clear();
  f.read("elevations_deg", elevations_deg);
  f.read("azimuth_step_deg", azimuth_step_deg);
  f.read("rate_hz", rate_hz);
  f.read("mount_height_m", mount_height_m);
  f.read("min_range_m", min_range_m);
  f.read("max_range_m", max_range_m);
  f.read("range_noise_m", range_noise_m);
  f.read("dropout", dropout);
  std::string order = to_string(scan_order);
  f.read("scan_order", order);
  scan_order = parse_scan_order(order, prefix + "scan_order");
  f.read("rolling_shutter", rolling_shutter);
  f.finish();
  validate(prefix);
}

SensorConfig SensorConfig::from_json(const nlohmann::json& json, const std::string& prefix) {
  SensorConfig c = lidar_preset("hdl64");
  c.apply_json(json, prefix);
  return c;
}

nlohmann::json SensorConfig::to_json() const {
  nlohmann::json j;
  j["name"] = name;
  j["elevations_deg"] = elevations_deg;
  j["beams"] = beams;
  j["elevation_max_deg"] = elevation_max_deg;
  j["elevation_min_deg"] = elevation_min_deg;
  j["azimuth_step_deg"] = azimuth_step_deg;
  j["rate_hz"] = rate_hz;
  j["mount_height_m"] = mount_height_m;
  j["min_range_m"] = min_range_m;
  j["max_range_m"] = max_range_m;
  j["range_noise_m"] = range_noise_m;
  j["dropout"] = dropout;
  j["scan_order"] = to_string(scan_order);
  j["rolling_shutter"] = rolling_shutter;
  return j;
}

void SensorConfig::validate(const std::string& p) const {
  using namespace detail;
  if (elevations_deg.empty()) {
    if (beams <= 0) throw core::ConfigError(p + "beams", fmt::format("must be >= 1, got {}", beams));
    if (beams > 1024) throw core::ConfigError(p + "beams", fmt::format("at most 1024, got {}", beams));
    if (!(elevation_max_deg >= elevation_min_deg)) {
      throw core::ConfigError(p + "elevation_min_deg", "must not exceed elevation_max_deg");
    }
  } else if (elevations_deg.size() > 1024) {
    throw core::ConfigError(p + "elevations_deg", "at most 1024 beams");
  }
  for (double e : beam_elevations_deg()) {
    if (!(e > -90.0 && e < 90.0)) {
      throw core::ConfigError(p + (elevations_deg.empty() ? "elevation_max_deg" : "elevations_deg"),
                              fmt::format("elevations must lie in (-90, 90) degrees, got {}", e));
    }
  }
  if (!(azimuth_step_deg >= 0.01 && azimuth_step_deg <= 360.0)) {
    throw core::ConfigError(p + "azimuth_step_deg", fmt::format("must be in [0.01, 360], got {}", azimuth_step_deg));
  }
  if (rays_per_sweep() > 20000000) {
    throw core::ConfigError(p + "azimuth_step_deg",
                            fmt::format("{} beams x {} columns exceed 20,000,000 rays per sweep", beam_count(), columns()));
  }
  require_positive(p + "rate_hz", rate_hz);
  require_non_negative(p + "mount_height_m", mount_height_m);
  require_non_negative(p + "min_range_m", min_range_m);
  require_positive(p + "max_range_m", max_range_m);
  if (!(max_range_m > min_range_m)) {
    throw core::ConfigError(p + "max_range_m", fmt::format("must exceed min_range_m ({})", min_range_m));
  }
  require_non_negative(p + "range_noise_m", range_noise_m);
  require_probability(p + "dropout", dropout);
}

}  // namespace sceneflow::sim
