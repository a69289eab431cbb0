#include "sceneflow/sim/world.hpp"

#include <array>
#include <cmath>

namespace sceneflow::sim {

using Eigen::Isometry3d;
using Eigen::Vector2d;
using Eigen::Vector3d;

std::string class_name(std::int32_t semantic) {
  static const std::array<const char*, 13> kNames = {
      "terrain", "road",       "sidewalk", "building",      "wall",      "pole",      "vegetation",
      "car",     "van",        "cyclist",  "pedestrian",    "flying_object", "background"};
  if (semantic < 0 || semantic >= static_cast<std::int32_t>(kNames.size())) return "unknown";
  return kNames[static_cast<std::size_t>(semantic)];
}

Vector2d Trajectory::position_at(double t) const {
  // Exact CTRV integration; the straight-line limit for tiny yaw rates.
  const double dyaw = yaw_rate * t;
  if (std::abs(dyaw) < 1e-9) {
    return start + speed * t * Vector2d(std::cos(yaw), std::sin(yaw));
  }
  const double r = speed / yaw_rate;
  return start + r * Vector2d(std::sin(yaw + dyaw) - std::sin(yaw), std::cos(yaw) - std::cos(yaw + dyaw));
}

Vector3d Terrain::smooth_normal(double x, double /*y*/) const {
  const double gx = grade + curvature * x;
  const double gy = cross_slope;
  return Vector3d(-gx, -gy, 1.0).normalized();
}

double Terrain::height(double x, double y) const {
  double h = smooth_height(x, y);
  for (const Bump& b : bumps) h += b.amplitude * std::sin(b.kx * x + b.ky * y + b.phase);
  return h;
}

Isometry3d World::place(const Vector2d& xy, double yaw, bool upright) const {
  Isometry3d pose = Isometry3d::Identity();
  const Eigen::Matrix3d yaw_r = Eigen::AngleAxisd(yaw, Vector3d::UnitZ()).toRotationMatrix();
  if (upright) {
    pose.linear() = yaw_r;
  } else {
    // Smallest rotation taking gravity's up onto the terrain normal, after the yaw.
    const Eigen::Quaterniond tilt =
        Eigen::Quaterniond::FromTwoVectors(Vector3d::UnitZ(), terrain.smooth_normal(xy.x(), xy.y()));
    pose.linear() = tilt.toRotationMatrix() * yaw_r;
  }
  pose.translation() = Vector3d(xy.x(), xy.y(), terrain.smooth_height(xy.x(), xy.y()));
  return pose;
}

Isometry3d World::object_pose(const WorldObject& object, double t) const {
  const Trajectory& tr = object.trajectory;
  return place(tr.position_at(t), tr.yaw_at(t), object.upright);
}

Isometry3d World::part_pose(const WorldObject& object, std::int32_t part, double t) const {
  Isometry3d pose = object_pose(object, t);
  if (!object.articulated() || part < 0 || static_cast<std::size_t>(part) >= object.swings.size()) return pose;
  const Swing& s = object.swings[static_cast<std::size_t>(part)];
  if (s.amplitude == 0.0) return pose;
  constexpr double kTwoPi = 6.28318530717958647692;
  const double angle = s.amplitude * std::sin(kTwoPi * s.frequency * t + s.phase);
  return pose * Eigen::Translation3d(s.pivot) * Eigen::AngleAxisd(angle, s.axis) * Eigen::Translation3d(-s.pivot);
}

Isometry3d World::ego_pose(double t) const { return place(ego.position_at(t), ego.yaw_at(t), false); }

Isometry3d World::sensor_pose(double t, double mount_height) const {
  return ego_pose(t) * Eigen::Translation3d(0.0, 0.0, mount_height);
}

RayCaster World::snapshot(double t, Part part) const {
  const auto wanted = [part](const WorldObject& o) {
    return part == Part::kAll || (part == Part::kMoving) == o.trajectory.moving();
  };
  std::vector<PosedShape> posed;
  std::size_t count = 0;
  for (const WorldObject& o : objects) count += wanted(o) ? o.shapes.size() : 0;
  posed.reserve(count);
  for (std::size_t i = 0; i < objects.size(); ++i) {
    if (!wanted(objects[i])) continue;
    const Isometry3d pose = object_pose(objects[i], t);
    const bool articulated = objects[i].articulated();
    for (std::size_t k = 0; k < objects[i].shapes.size(); ++k) {
      const Shape& s = objects[i].shapes[k];
      const auto part = static_cast<std::int32_t>(k);
      posed.push_back(PosedShape{s, (articulated ? part_pose(objects[i], part, t) : pose) * s.pose,
                                 static_cast<std::int32_t>(i), part});
    }
  }
  return RayCaster(std::move(posed), part == Part::kMoving ? nullptr : ground);
}

std::int32_t World::find_object(std::int32_t id) const {
  for (std::size_t i = 0; i < objects.size(); ++i) {
    if (objects[i].id == id) return static_cast<std::int32_t>(i);
  }
  return -1;
}

}  // namespace sceneflow::sim
