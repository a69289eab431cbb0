#pragma once
// Small worlds and sensors that keep the simulator's tests well under a second.

#include <memory>
#include <vector>

#include "sceneflow/sim/height_field.hpp"
#include "sceneflow/sim/sensor_config.hpp"
#include "sceneflow/sim/world.hpp"
#include "support/sim_reference.hpp"

namespace sceneflow::test {

/// A constant-speed, constant-yaw-rate ego path: `on` puts it in a world, `sensor` is the sensor's pose on it at
/// time t, `h` above the vehicle, from the closed form (planar_pose), not from the simulator's pose code.
struct EgoPath {
  double x0 = 0.0, y0 = -1.0, yaw = 0.05, speed = 10.0, yaw_rate = 0.2;

  sim::World on(sim::World w) const {
    w.ego.start = Eigen::Vector2d(x0, y0);
    w.ego.yaw = yaw;
    w.ego.speed = speed;
    w.ego.yaw_rate = yaw_rate;
    return w;
  }
  Eigen::Isometry3d sensor(double t, double h) const { return planar_pose(x0, y0, yaw, speed, yaw_rate, t, h); }
};

/// 16 beams from +2 to -24 deg, 1 deg azimuth steps, no noise or dropout.
inline sim::SensorConfig small_sensor() {
  sim::SensorConfig s;
  s.name = "test";
  s.elevations_deg.clear();
  s.beams = 16;
  s.elevation_max_deg = 2.0;
  s.elevation_min_deg = -24.0;
  s.azimuth_step_deg = 1.0;
  s.mount_height_m = 1.8;
  s.min_range_m = 0.5;
  s.max_range_m = 80.0;
  s.range_noise_m = 0.0;
  s.dropout = 0.0;
  s.scan_order = sim::ScanOrder::kBeamMajor;
  return s;
}

/// A flat height field z = 0 over [-x, x] x [-y, y].
inline std::shared_ptr<const sim::HeightField> flat_ground(double x = 100, double y = 100, double cell = 2.0) {
  const int nx = static_cast<int>(2 * x / cell), ny = static_cast<int>(2 * y / cell);
  return std::make_shared<sim::HeightField>(-x, -y, cell, nx, ny,
                                            std::vector<double>(static_cast<std::size_t>(nx + 1) * (ny + 1), 0.0));
}

/// A box standing on the ground: footprint centre (x, y), heading yaw.
inline sim::WorldObject box_object(std::int32_t id, double x, double y, double yaw, const Eigen::Vector3d& half,
                                   sim::SemanticClass cls = sim::SemanticClass::kBuilding) {
  sim::WorldObject o;
  o.id = id;
  o.semantic = cls;
  o.upright = cls != sim::SemanticClass::kCar;
  o.trajectory.start = Eigen::Vector2d(x, y);
  o.trajectory.yaw = yaw;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = Eigen::Vector3d(0, 0, half.z());
  o.shapes.push_back(sim::Shape::box(half, pose));
  return o;
}

/// Flat ground, walls around the ego at +-12 m (y) and 30 m (x), a few boxes.
inline sim::World static_street() {
  sim::World w;
  w.ground = flat_ground();
  w.road_half_width = 5.0;
  w.objects.push_back(box_object(1, 10.0, 12.0, 0.0, Eigen::Vector3d(40, 1, 6)));
  w.objects.push_back(box_object(2, 10.0, -12.0, 0.0, Eigen::Vector3d(40, 1, 6)));
  w.objects.push_back(box_object(3, 30.0, 0.0, 0.0, Eigen::Vector3d(1, 12, 6)));
  w.objects.push_back(box_object(4, 12.0, 5.0, 0.3, Eigen::Vector3d(2.2, 0.9, 0.8), sim::SemanticClass::kCar));
  return w;
}

}  // namespace sceneflow::test
