#pragma once
/// The world's primitives and their exact ray intersections. Every shape is
/// defined in its own frame; a rigid pose places it in its object's frame.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <optional>

namespace sceneflow::sim {

/// Kind of primitive. In its own frame:
/// kBox: centred, half extents `size`;
/// kCylinder: axis along z, radius size.x(), half height size.z(), capped;
/// kEllipsoid: centred, semi-axes `size`;
/// kRectangle: the finite plane z = 0, half extents size.x(), size.y(), two-sided.
enum class ShapeKind : std::uint8_t { kBox, kCylinder, kEllipsoid, kRectangle };

/// One primitive: its kind, size (metres) and pose in its object's frame.
struct Shape {
  ShapeKind kind = ShapeKind::kBox;
  Eigen::Vector3d size = Eigen::Vector3d::Ones();
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  ///< object_from_shape

  static Shape box(const Eigen::Vector3d& half_extents, const Eigen::Isometry3d& pose);
  static Shape cylinder(double radius, double half_height, const Eigen::Isometry3d& pose);
  static Shape ellipsoid(const Eigen::Vector3d& semi_axes, const Eigen::Isometry3d& pose);
  static Shape rectangle(double half_x, double half_y, const Eigen::Isometry3d& pose);
};

/// A ray hit in the frame the ray was given in: parameter t along the ray
/// (distance when the direction has unit length) and the unit surface normal,
/// facing the ray's origin.
struct SurfaceHit {
  double t = 0.0;
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
};

/// Nearest intersection with t in (t_min, t_max) of the ray origin + t * dir
/// with `shape`, both given in the shape's own frame (`shape.pose` ignored).
/// A ray starting inside a closed shape hits its inside surface.
std::optional<SurfaceHit> intersect_local(const Shape& shape, const Eigen::Vector3d& origin,
                                          const Eigen::Vector3d& dir, double t_min, double t_max);

/// Axis-aligned bounds in some frame.
struct Aabb {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300);
  Eigen::Vector3d hi = Eigen::Vector3d::Constant(-1e300);

  bool empty() const { return (lo.array() > hi.array()).any(); }
  void extend(const Eigen::Vector3d& p) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  void extend(const Aabb& other) {
    lo = lo.cwiseMin(other.lo);
    hi = hi.cwiseMax(other.hi);
  }
  /// Entry/exit parameters of a ray (inv_dir = 1/dir componentwise) clipped to
  /// [t_min, t_max]; false when it misses.
  bool clip(const Eigen::Vector3d& origin, const Eigen::Vector3d& inv_dir, double& t_min,
            double& t_max) const;
};

/// Bounds of `shape` placed by `frame_from_shape` (tight for boxes and
/// rectangles, conservative for round shapes).
Aabb shape_bounds(const Shape& shape, const Eigen::Isometry3d& frame_from_shape);

/// Surface area of the shape (ellipsoids: Knud Thomsen's approximation, <1.1% error).
double shape_area(const Shape& shape);

}  // namespace sceneflow::sim
