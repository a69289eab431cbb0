#include "sceneflow/sim/height_field.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "sceneflow/core/error.hpp"

namespace sceneflow::sim {

using Eigen::Vector3d;

HeightField::HeightField(double x0, double y0, double cell, int nx, int ny, std::vector<double> heights)
    : x0_(x0), y0_(y0), cell_(cell), nx_(nx), ny_(ny), heights_(std::move(heights)) {
  if (!(cell > 0.0)) throw core::ConfigError("height_field.cell", "must be > 0, got " + std::to_string(cell));
  if (nx <= 0 || ny <= 0) throw core::ConfigError("height_field.size", "needs at least one cell per axis");
  if (heights_.size() != static_cast<std::size_t>(nx + 1) * static_cast<std::size_t>(ny + 1)) {
    throw core::ConfigError("height_field.heights", "expected (nx+1)*(ny+1) = " +
                                                        std::to_string((nx + 1) * (ny + 1)) + " values, got " +
                                                        std::to_string(heights_.size()));
  }
  cell_min_.resize(static_cast<std::size_t>(nx) * ny);
  cell_max_.resize(cell_min_.size());
  min_h_ = std::numeric_limits<double>::infinity();
  max_h_ = -min_h_;
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      const double a = vertex(i, j), b = vertex(i + 1, j), c = vertex(i, j + 1), d = vertex(i + 1, j + 1);
      const double lo = std::min({a, b, c, d});
      const double hi = std::max({a, b, c, d});
      // A small margin keeps the skip test conservative under rounding.
      cell_min_[static_cast<std::size_t>(j) * nx + i] = lo - 1e-9;
      cell_max_[static_cast<std::size_t>(j) * nx + i] = hi + 1e-9;
      min_h_ = std::min(min_h_, lo);
      max_h_ = std::max(max_h_, hi);
    }
  }
}

double HeightField::height(double x, double y) const {
  const double fx = std::clamp((x - x0_) / cell_, 0.0, static_cast<double>(nx_));
  const double fy = std::clamp((y - y0_) / cell_, 0.0, static_cast<double>(ny_));
  const int i = std::min(static_cast<int>(fx), nx_ - 1);
  const int j = std::min(static_cast<int>(fy), ny_ - 1);
  const double u = fx - i, v = fy - j;
  const double h00 = vertex(i, j), h10 = vertex(i + 1, j), h01 = vertex(i, j + 1), h11 = vertex(i + 1, j + 1);
  if (u >= v) return h00 + (h10 - h00) * u + (h11 - h10) * v;
  return h00 + (h11 - h01) * u + (h01 - h00) * v;
}

std::optional<SurfaceHit> HeightField::intersect_cell(int i, int j, const Vector3d& o, const Vector3d& d,
                                                      double t_in, double t_out) const {
  const double h00 = vertex(i, j), h10 = vertex(i + 1, j), h01 = vertex(i, j + 1), h11 = vertex(i + 1, j + 1);
  // Cell-local coordinates u, v in [0, 1]; each triangle is a plane z = h + a*u + b*v.
  const double u0 = (o.x() - x0_) / cell_ - i, v0 = (o.y() - y0_) / cell_ - j;
  const double du = d.x() / cell_, dv = d.y() / cell_;
  std::optional<SurfaceHit> best;
  struct Tri {
    double a, b;
    bool lower;  // u >= v
  };
  const Tri tris[2] = {{h10 - h00, h11 - h10, true}, {h11 - h01, h01 - h00, false}};
  constexpr double kEps = 1e-9;
  for (const Tri& tri : tris) {
    const double denom = d.z() - tri.a * du - tri.b * dv;
    if (denom == 0.0) continue;
    const double t = (h00 + tri.a * u0 + tri.b * v0 - o.z()) / denom;
    if (!(t >= t_in - kEps) || !(t <= t_out + kEps)) continue;
    if (best && t >= best->t) continue;
    const double u = u0 + t * du, v = v0 + t * dv;
    if (u < -kEps || u > 1 + kEps || v < -kEps || v > 1 + kEps) continue;
    if (tri.lower ? (u < v - kEps) : (u > v + kEps)) continue;
    // Plane z = h00 + a (x - xc)/cell + b (y - yc)/cell: normal (-a/cell, -b/cell, 1).
    Vector3d n(-tri.a / cell_, -tri.b / cell_, 1.0);
    n.normalize();
    if (n.dot(d) > 0) n = -n;
    best = SurfaceHit{t, n};
  }
  return best;
}

std::optional<SurfaceHit> HeightField::intersect(const Vector3d& o, const Vector3d& d, double t_min,
                                                 double t_max) const {
  if (empty()) return std::nullopt;
  // Clip the ray to the grid's footprint (2D slabs).
  double t0 = t_min, t1 = t_max;
  const double lo[2] = {x0_, y0_}, hi[2] = {x1(), y1()};
  for (int a = 0; a < 2; ++a) {
    if (d[a] == 0.0) {
      if (o[a] < lo[a] || o[a] > hi[a]) return std::nullopt;
      continue;
    }
    double ta = (lo[a] - o[a]) / d[a], tb = (hi[a] - o[a]) / d[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  if (!(t0 <= t1)) return std::nullopt;
  // Also clip to the height band [min_h, max_h]: outside it no cell can be hit.
  if (d.z() != 0.0) {
    double ta = (min_h_ - o.z()) / d.z(), tb = (max_h_ - o.z()) / d.z();
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    if (!(t0 <= t1)) return std::nullopt;
  } else if (o.z() < min_h_ || o.z() > max_h_) {
    return std::nullopt;
  }

  // 2D DDA over the cells (Amanatides & Woo).
  const Vector3d p = o + t0 * d;
  int i = std::clamp(static_cast<int>(std::floor((p.x() - x0_) / cell_)), 0, nx_ - 1);
  int j = std::clamp(static_cast<int>(std::floor((p.y() - y0_) / cell_)), 0, ny_ - 1);
  const int step_i = d.x() > 0 ? 1 : -1;
  const int step_j = d.y() > 0 ? 1 : -1;
  const double inf = std::numeric_limits<double>::infinity();
  const double dt_x = d.x() != 0.0 ? cell_ / std::abs(d.x()) : inf;
  const double dt_y = d.y() != 0.0 ? cell_ / std::abs(d.y()) : inf;
  double next_x = inf, next_y = inf;
  if (d.x() != 0.0) next_x = (x0_ + (i + (step_i > 0 ? 1 : 0)) * cell_ - o.x()) / d.x();
  if (d.y() != 0.0) next_y = (y0_ + (j + (step_j > 0 ? 1 : 0)) * cell_ - o.y()) / d.y();
  double t_cell = t0;
  while (t_cell <= t1) {
    const double t_exit = std::min({next_x, next_y, t1});
    const double za = o.z() + t_cell * d.z(), zb = o.z() + t_exit * d.z();
    const std::size_t c = static_cast<std::size_t>(j) * nx_ + i;
    if (std::min(za, zb) <= cell_max_[c] && std::max(za, zb) >= cell_min_[c]) {
      if (auto hit = intersect_cell(i, j, o, d, t_cell, t_exit)) {
        if (hit->t > t_min && hit->t < t_max) return hit;
      }
    }
    if (t_exit >= t1) break;
    if (next_x < next_y) {
      i += step_i;
      if (i < 0 || i >= nx_) break;
      t_cell = next_x;
      next_x += dt_x;
    } else {
      j += step_j;
      if (j < 0 || j >= ny_) break;
      t_cell = next_y;
      next_y += dt_y;
    }
  }
  return std::nullopt;
}

}  // namespace sceneflow::sim
