#pragma once
// Naive references for the simulator's tests: brute-force ray casting,
// a fine ray march over a height function, closed-form planar poses and
// brute-force nearest neighbours. Slow and obviously correct on purpose.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <functional>
#include <limits>
#include <optional>
#include <vector>

#include "sceneflow/core/point_cloud.hpp"
#include "sceneflow/sim/ray_caster.hpp"
#include "sceneflow/sim/shapes.hpp"

namespace sceneflow::test {

/// Nearest hit over every shape, without any acceleration structure.
inline std::optional<std::pair<double, int>> brute_force_cast(const std::vector<sim::PosedShape>& shapes,
                                                              const Eigen::Vector3d& origin,
                                                              const Eigen::Vector3d& dir, double t_max) {
  std::optional<std::pair<double, int>> best;
  for (std::size_t s = 0; s < shapes.size(); ++s) {
    const Eigen::Isometry3d inv = shapes[s].world_from_shape.inverse();
    const auto hit = sim::intersect_local(shapes[s].shape, inv * origin, inv.linear() * dir, 1e-6,
                                          best ? best->first : t_max);
    if (hit) best = std::make_pair(hit->t, static_cast<int>(s));
  }
  return best;
}

/// First crossing of z = height(x, y) by the ray, found by marching with
/// `step` and bisecting; nullopt if none before t_max.
inline std::optional<double> march_height(const std::function<double(double, double)>& height,
                                          const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_max,
                                          double step) {
  auto above = [&](double t) {
    const Eigen::Vector3d p = o + t * d;
    return p.z() - height(p.x(), p.y());
  };
  double t0 = 0.0;
  double f0 = above(t0);
  for (double t1 = step; t1 <= t_max + step; t1 += step) {
    const double tt = std::min(t1, t_max);
    const double f1 = above(tt);
    if ((f0 > 0) != (f1 > 0)) {
      double a = t0, b = tt;
      for (int k = 0; k < 60; ++k) {
        const double m = 0.5 * (a + b);
        if ((above(m) > 0) == (f0 > 0)) a = m; else b = m;
      }
      return 0.5 * (a + b);
    }
    t0 = tt;
    f0 = f1;
    if (tt >= t_max) break;
  }
  return std::nullopt;
}

/// world_from_body on flat ground (z = 0) for constant speed v and yaw rate w,
/// closed-form, with the body raised by `height`.
inline Eigen::Isometry3d planar_pose(double x0, double y0, double yaw0, double v, double w, double t,
                                     double height = 0.0) {
  double x, y;
  if (w == 0.0) {
    x = x0 + v * t * std::cos(yaw0);
    y = y0 + v * t * std::sin(yaw0);
  } else {
    x = x0 + v / w * (std::sin(yaw0 + w * t) - std::sin(yaw0));
    y = y0 - v / w * (std::cos(yaw0 + w * t) - std::cos(yaw0));
  }
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.linear() = Eigen::AngleAxisd(yaw0 + w * t, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  p.translation() = Eigen::Vector3d(x, y, height);
  return p;
}

/// Distance from q to its nearest row of `points` (brute force).
inline double nearest_distance(const core::Points& points, const Eigen::Vector3f& q) {
  double best = std::numeric_limits<double>::infinity();
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    best = std::min(best, static_cast<double>((points.row(i).transpose() - q).squaredNorm()));
  }
  return std::sqrt(best);
}

}  // namespace sceneflow::test
