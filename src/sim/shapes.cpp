#include "sceneflow/sim/shapes.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace sceneflow::sim {

using Eigen::Vector3d;

Shape Shape::box(const Vector3d& half_extents, const Eigen::Isometry3d& pose) {
  return {ShapeKind::kBox, half_extents, pose};
}
Shape Shape::cylinder(double radius, double half_height, const Eigen::Isometry3d& pose) {
  return {ShapeKind::kCylinder, Vector3d(radius, radius, half_height), pose};
}
Shape Shape::ellipsoid(const Vector3d& semi_axes, const Eigen::Isometry3d& pose) {
  return {ShapeKind::kEllipsoid, semi_axes, pose};
}
Shape Shape::rectangle(double half_x, double half_y, const Eigen::Isometry3d& pose) {
  return {ShapeKind::kRectangle, Vector3d(half_x, half_y, 0.0), pose};
}

namespace {

Vector3d facing(const Vector3d& normal, const Vector3d& dir) { return normal.dot(dir) > 0 ? -normal : normal; }

std::optional<SurfaceHit> intersect_box(const Vector3d& half, const Vector3d& o, const Vector3d& d, double t_min,
                                        double t_max) {
  double t_near = -std::numeric_limits<double>::infinity();
  double t_far = std::numeric_limits<double>::infinity();
  int near_axis = -1;
  int far_axis = -1;
  for (int a = 0; a < 3; ++a) {
    if (d[a] == 0.0) {
      if (o[a] < -half[a] || o[a] > half[a]) return std::nullopt;
      continue;
    }
    const double inv = 1.0 / d[a];
    double t0 = (-half[a] - o[a]) * inv;
    double t1 = (half[a] - o[a]) * inv;
    if (t0 > t1) std::swap(t0, t1);
    if (t0 > t_near) {
      t_near = t0;
      near_axis = a;
    }
    if (t1 < t_far) {
      t_far = t1;
      far_axis = a;
    }
  }
  if (t_near > t_far) return std::nullopt;
  double t = t_near;
  int axis = near_axis;
  if (!(t > t_min)) {  // origin inside (or behind the entry): the exit face
    t = t_far;
    axis = far_axis;
  }
  if (!(t > t_min) || !(t < t_max) || axis < 0) return std::nullopt;
  Vector3d n = Vector3d::Zero();
  n[axis] = 1.0;
  return SurfaceHit{t, facing(n, d)};
}

// Smallest root of a t^2 + 2 b t + c = 0 in (t_min, t_max) that also passes `accept`.
template <typename Accept>
std::optional<double> quadratic_root(double a, double b, double c, double t_min, double t_max, Accept accept) {
  if (a <= 0.0) return std::nullopt;
  const double disc = b * b - a * c;
  if (disc < 0.0) return std::nullopt;
  const double s = std::sqrt(disc);
  // Numerically stable pair of roots.
  const double q = b > 0 ? -(b + s) : -(b - s);
  double r0 = q / a;
  double r1 = q != 0.0 ? c / q : r0;
  if (r0 > r1) std::swap(r0, r1);
  for (double r : {r0, r1}) {
    if (r > t_min && r < t_max && accept(r)) return r;
  }
  return std::nullopt;
}

std::optional<SurfaceHit> intersect_cylinder(double radius, double half_height, const Vector3d& o,
                                             const Vector3d& d, double t_min, double t_max) {
  std::optional<SurfaceHit> best;
  const double a = d.x() * d.x() + d.y() * d.y();
  const double b = o.x() * d.x() + o.y() * d.y();
  const double c = o.x() * o.x() + o.y() * o.y() - radius * radius;
  if (auto t = quadratic_root(a, b, c, t_min, t_max, [&](double r) {
        return std::abs(o.z() + r * d.z()) <= half_height;
      })) {
    const Vector3d p = o + *t * d;
    best = SurfaceHit{*t, facing(Vector3d(p.x(), p.y(), 0.0).normalized(), d)};
  }
  if (d.z() != 0.0) {
    for (double zc : {-half_height, half_height}) {
      const double t = (zc - o.z()) / d.z();
      if (!(t > t_min) || !(t < (best ? best->t : t_max))) continue;
      const double x = o.x() + t * d.x();
      const double y = o.y() + t * d.y();
      if (x * x + y * y <= radius * radius) best = SurfaceHit{t, facing(Vector3d::UnitZ(), d)};
    }
  }
  return best;
}

std::optional<SurfaceHit> intersect_ellipsoid(const Vector3d& semi, const Vector3d& o, const Vector3d& d,
                                              double t_min, double t_max) {
  // Scaling to the unit sphere keeps the ray parameter t unchanged.
  const Vector3d os = o.cwiseQuotient(semi);
  const Vector3d ds = d.cwiseQuotient(semi);
  auto t = quadratic_root(ds.squaredNorm(), os.dot(ds), os.squaredNorm() - 1.0, t_min, t_max,
                          [](double) { return true; });
  if (!t) return std::nullopt;
  const Vector3d p = o + *t * d;
  const Vector3d n = p.cwiseQuotient(semi.cwiseProduct(semi)).normalized();
  return SurfaceHit{*t, facing(n, d)};
}

std::optional<SurfaceHit> intersect_rectangle(double hx, double hy, const Vector3d& o, const Vector3d& d,
                                              double t_min, double t_max) {
  if (d.z() == 0.0) return std::nullopt;
  const double t = -o.z() / d.z();
  if (!(t > t_min) || !(t < t_max)) return std::nullopt;
  const double x = o.x() + t * d.x();
  const double y = o.y() + t * d.y();
  if (std::abs(x) > hx || std::abs(y) > hy) return std::nullopt;
  return SurfaceHit{t, facing(Vector3d::UnitZ(), d)};
}

}  // namespace

std::optional<SurfaceHit> intersect_local(const Shape& shape, const Vector3d& origin, const Vector3d& dir,
                                          double t_min, double t_max) {
  switch (shape.kind) {
    case ShapeKind::kBox:
      return intersect_box(shape.size, origin, dir, t_min, t_max);
    case ShapeKind::kCylinder:
      return intersect_cylinder(shape.size.x(), shape.size.z(), origin, dir, t_min, t_max);
    case ShapeKind::kEllipsoid:
      return intersect_ellipsoid(shape.size, origin, dir, t_min, t_max);
    case ShapeKind::kRectangle:
      return intersect_rectangle(shape.size.x(), shape.size.y(), origin, dir, t_min, t_max);
  }
  return std::nullopt;
}

bool Aabb::clip(const Vector3d& origin, const Vector3d& inv_dir, double& t_min, double& t_max) const {
  for (int a = 0; a < 3; ++a) {
    double t0 = (lo[a] - origin[a]) * inv_dir[a];
    double t1 = (hi[a] - origin[a]) * inv_dir[a];
    if (std::isnan(t0) || std::isnan(t1)) {  // 0 * inf: origin on a slab plane, direction parallel
      if (origin[a] < lo[a] || origin[a] > hi[a]) return false;
      continue;
    }
    if (t0 > t1) std::swap(t0, t1);
    t_min = std::max(t_min, t0);
    t_max = std::min(t_max, t1);
    if (t_min > t_max) return false;
  }
  return true;
}

Aabb shape_bounds(const Shape& shape, const Eigen::Isometry3d& frame_from_shape) {
  // Half extents of a local box enclosing the shape, mapped through |R|.
  Vector3d half = shape.size;
  if (shape.kind == ShapeKind::kCylinder) half = Vector3d(shape.size.x(), shape.size.x(), shape.size.z());
  const Eigen::Matrix3d abs_r = frame_from_shape.linear().cwiseAbs();
  const Vector3d extent = abs_r * half;
  const Vector3d centre = frame_from_shape.translation();
  Aabb box;
  box.lo = centre - extent;
  box.hi = centre + extent;
  return box;
}

double shape_area(const Shape& shape) {
  const Vector3d& s = shape.size;
  constexpr double kPi = 3.14159265358979323846;
  switch (shape.kind) {
    case ShapeKind::kBox:
      return 8.0 * (s.x() * s.y() + s.y() * s.z() + s.x() * s.z());
    case ShapeKind::kCylinder:
      return 2.0 * kPi * s.x() * (2.0 * s.z()) + 2.0 * kPi * s.x() * s.x();
    case ShapeKind::kEllipsoid: {
      constexpr double p = 1.6075;
      const double ab = std::pow(s.x() * s.y(), p);
      const double ac = std::pow(s.x() * s.z(), p);
      const double bc = std::pow(s.y() * s.z(), p);
      return 4.0 * kPi * std::pow((ab + ac + bc) / 3.0, 1.0 / p);
    }
    case ShapeKind::kRectangle:
      return 4.0 * s.x() * s.y();
  }
  return 0.0;
}

}  // namespace sceneflow::sim
