#pragma once
/// A procedural driving world: terrain, road, static structures and moving
/// agents, each a rigid body with an exact pose at any time t.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "sceneflow/sim/height_field.hpp"
#include "sceneflow/sim/ray_caster.hpp"
#include "sceneflow/sim/shapes.hpp"
#include "sceneflow/sim/world_config.hpp"

namespace sceneflow::sim {

/// Per-point semantic class, stored as the "class" label (int32).
enum class SemanticClass : std::int32_t {
  kTerrain = 0,
  kRoad = 1,
  kSidewalk = 2,  ///< sidewalk slabs and their kerbs
  kBuilding = 3,
  kWall = 4,
  kPole = 5,
  kVegetation = 6,
  kCar = 7,
  kVan = 8,
  kCyclist = 9,
  kPedestrian = 10,
  kFlyingObject = 11,
  kBackground = 12,
};

/// "terrain", "road", ... ("unknown" outside the enum).
std::string class_name(std::int32_t semantic);

/// Planar motion with constant speed and yaw rate (CTRV) in world x-y;
/// a static object has speed = yaw_rate = 0.
struct Trajectory {
  Eigen::Vector2d start = Eigen::Vector2d::Zero();  ///< x, y at t = 0
  double yaw = 0.0;                                 ///< heading at t = 0 (rad, from +x towards +y)
  double speed = 0.0;                               ///< m/s along the heading
  double yaw_rate = 0.0;                            ///< rad/s

  Eigen::Vector2d position_at(double t) const;
  double yaw_at(double t) const { return yaw + yaw_rate * t; }
  bool moving() const { return speed != 0.0 || yaw_rate != 0.0; }
};

/// The smooth part of the terrain and its bumps.
struct Terrain {
  double grade = 0.0;
  double cross_slope = 0.0;
  double curvature = 0.0;
  struct Bump {
    double kx = 0, ky = 0, phase = 0, amplitude = 0;  ///< amplitude * sin(kx x + ky y + phase)
  };
  std::vector<Bump> bumps;

  double smooth_height(double x, double y) const { return grade * x + cross_slope * y + 0.5 * curvature * x * x; }
  /// Unit normal of the smooth surface at (x, y).
  Eigen::Vector3d smooth_normal(double x, double y) const;
  double height(double x, double y) const;
};

/// A limb's swing about a joint of its object (a walking pedestrian's legs and arms): the shape turns about
/// `axis` through `pivot` (both in the object frame) by amplitude · sin(2π · frequency · t + phase).
struct Swing {
  Eigen::Vector3d pivot = Eigen::Vector3d::Zero();
  Eigen::Vector3d axis = Eigen::Vector3d::UnitY();  ///< unit
  double amplitude = 0.0;                           ///< rad; 0: the shape is rigid with its object
  double frequency = 0.0;                           ///< Hz
  double phase = 0.0;                               ///< rad
};

/// A body of the world: rigid, or articulated where `swings` moves some of its shapes. Its shapes are given in
/// the object frame: x forward, z up, origin on the ground at the footprint centre.
struct WorldObject {
  std::int32_t id = 1;                              ///< "object_id" label; 0 is the height-field ground
  SemanticClass semantic = SemanticClass::kBuilding;
  bool ground = false;                              ///< its points count as ground (sidewalks)
  /// true: z axis along gravity (buildings, poles, trees); false: along the
  /// terrain's normal (vehicles, people, sidewalk slabs).
  bool upright = true;
  Trajectory trajectory;
  float reflectivity = 0.5f;                        ///< 0..1, scales the intensity
  std::vector<Shape> shapes;
  /// Empty (a rigid body), or one per shape: how each shape swings about its joint while the object moves.
  std::vector<Swing> swings;

  bool articulated() const { return !swings.empty() && trajectory.moving(); }
};

/// The world (gravity-aligned frame, x along the road, z up). Built by
/// generate_world, or by hand in tests.
struct World {
  Terrain terrain;
  std::shared_ptr<const HeightField> ground;  ///< may be null: no ground at all
  double road_half_width = 0.0;               ///< |y| <= this is road, beyond it terrain
  float road_reflectivity = 0.15f;
  float terrain_reflectivity = 0.3f;
  std::vector<WorldObject> objects;
  Trajectory ego;                             ///< the vehicle carrying the sensor

  /// world_from_object at time t: position on the smooth terrain, yaw about
  /// the terrain normal (or gravity for upright objects).
  Eigen::Isometry3d object_pose(const WorldObject& object, double t) const;
  /// world_from_object of shape `part` of `object` at time t: object_pose composed with the part's swing (the
  /// identity for a rigid object, a still one, or a part that does not swing).
  Eigen::Isometry3d part_pose(const WorldObject& object, std::int32_t part, double t) const;
  /// world_from_vehicle of the ego vehicle at time t (on the smooth terrain).
  Eigen::Isometry3d ego_pose(double t) const;
  /// world_from_sensor: the ego pose raised by the mount height.
  Eigen::Isometry3d sensor_pose(double t, double mount_height) const;
  /// Which primitives a snapshot holds: all of them (and the ground), the static world only (objects that
  /// do not move, and the ground), or the moving objects only (no ground).
  enum class Part { kAll, kStatic, kMoving };
  /// The primitives of `part` placed at time t, ready for casting.
  RayCaster snapshot(double t, Part part = Part::kAll) const;
  /// Road or terrain for a ground hit at world (x, y).
  SemanticClass ground_class(double /*x*/, double y) const {
    return std::abs(y) <= road_half_width ? SemanticClass::kRoad : SemanticClass::kTerrain;
  }
  /// Index of the object with this id, or -1.
  std::int32_t find_object(std::int32_t id) const;
  /// The pose placing a frame at (x, y) with heading yaw on the smooth terrain.
  Eigen::Isometry3d place(const Eigen::Vector2d& xy, double yaw, bool upright) const;
};

/// A random world drawn from `config` (validated first); same seed, same world.
World generate_world(const WorldConfig& config, std::uint64_t seed);

}  // namespace sceneflow::sim
