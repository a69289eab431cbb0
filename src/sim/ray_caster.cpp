#include "sceneflow/sim/ray_caster.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "sceneflow/core/error.hpp"

namespace sceneflow::sim {

using Eigen::Vector3d;

namespace {
// A shape covering more cells than this is tested for every ray instead
// (e.g. a flying-domain backdrop); keeps the grid small.
constexpr std::int64_t kMaxCellsPerShape = 4096;
constexpr int kMaxGridCells = 1 << 20;
}  // namespace

RayCaster::RayCaster(std::vector<PosedShape> shapes, std::shared_ptr<const HeightField> ground, double cell_size)
    : shapes_(std::move(shapes)), ground_(std::move(ground)), cell_(cell_size) {
  if (!(cell_size > 0.0)) {
    throw core::ConfigError("ray_caster.cell_size", "must be > 0, got " + std::to_string(cell_size));
  }
  prepared_.reserve(shapes_.size());
  Aabb all;
  for (const PosedShape& s : shapes_) {
    Prepared p;
    p.shape_from_world_r = s.world_from_shape.linear().transpose();
    p.world_t = s.world_from_shape.translation();
    p.bounds = shape_bounds(s.shape, s.world_from_shape);
    // Pad so that the bounds test never rejects a grazing hit because of rounding.
    p.bounds.lo.array() -= 1e-6;
    p.bounds.hi.array() += 1e-6;
    all.extend(p.bounds);
    prepared_.push_back(p);
  }
  if (shapes_.empty()) return;
  z_lo_ = all.lo.z();
  z_hi_ = all.hi.z();
  x0_ = all.lo.x();
  y0_ = all.lo.y();
  // Grow the cell if the footprint would need an enormous grid.
  for (;;) {
    nx_ = std::max(1, static_cast<int>(std::ceil((all.hi.x() - x0_) / cell_)));
    ny_ = std::max(1, static_cast<int>(std::ceil((all.hi.y() - y0_) / cell_)));
    if (static_cast<std::int64_t>(nx_) * ny_ <= kMaxGridCells) break;
    cell_ *= 2.0;
  }
  auto cell_range = [&](const Aabb& b, int& i0, int& i1, int& j0, int& j1) {
    i0 = std::clamp(static_cast<int>(std::floor((b.lo.x() - x0_) / cell_)), 0, nx_ - 1);
    i1 = std::clamp(static_cast<int>(std::floor((b.hi.x() - x0_) / cell_)), 0, nx_ - 1);
    j0 = std::clamp(static_cast<int>(std::floor((b.lo.y() - y0_) / cell_)), 0, ny_ - 1);
    j1 = std::clamp(static_cast<int>(std::floor((b.hi.y() - y0_) / cell_)), 0, ny_ - 1);
  };
  std::vector<std::int32_t> counts(static_cast<std::size_t>(nx_) * ny_ + 1, 0);
  std::vector<char> in_grid(shapes_.size(), 0);
  for (std::size_t s = 0; s < shapes_.size(); ++s) {
    int i0, i1, j0, j1;
    cell_range(prepared_[s].bounds, i0, i1, j0, j1);
    if (static_cast<std::int64_t>(i1 - i0 + 1) * (j1 - j0 + 1) > kMaxCellsPerShape) {
      unbounded_.push_back(static_cast<std::int32_t>(s));
      continue;
    }
    in_grid[s] = 1;
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i) ++counts[static_cast<std::size_t>(j) * nx_ + i + 1];
  }
  for (std::size_t c = 1; c < counts.size(); ++c) counts[c] += counts[c - 1];
  cell_start_ = counts;
  cell_items_.assign(static_cast<std::size_t>(counts.back()), 0);
  std::vector<std::int32_t> fill(counts.begin(), counts.end() - 1);
  for (std::size_t s = 0; s < shapes_.size(); ++s) {
    if (!in_grid[s]) continue;
    int i0, i1, j0, j1;
    cell_range(prepared_[s].bounds, i0, i1, j0, j1);
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i)
        cell_items_[static_cast<std::size_t>(fill[static_cast<std::size_t>(j) * nx_ + i]++)] =
            static_cast<std::int32_t>(s);
  }
}

void RayCaster::test_shape(std::int32_t s, const Vector3d& origin, const Vector3d& dir, const Vector3d& inv_dir,
                           double t_min, double& t_best, std::optional<RayHit>& best) const {
  const Prepared& p = prepared_[static_cast<std::size_t>(s)];
  double a = t_min, b = t_best;
  if (!p.bounds.clip(origin, inv_dir, a, b)) return;
  const Vector3d o = p.shape_from_world_r * (origin - p.world_t);
  const Vector3d d = p.shape_from_world_r * dir;
  const PosedShape& shape = shapes_[static_cast<std::size_t>(s)];
  if (auto hit = intersect_local(shape.shape, o, d, t_min, t_best)) {
    t_best = hit->t;
    best = RayHit{hit->t, shape.world_from_shape.linear() * hit->normal, s, shape.object, shape.part};
  }
}

void RayCaster::cast_shapes(const Vector3d& origin, const Vector3d& dir, double t_min, double& t_best,
                            std::optional<RayHit>& best) const {
  const Vector3d inv_dir = dir.cwiseInverse();
  for (std::int32_t s : unbounded_) test_shape(s, origin, dir, inv_dir, t_min, t_best, best);
  if (cell_items_.empty()) return;

  // Clip to the grid's box (x, y and the shapes' z range).
  Aabb grid;
  grid.lo = Vector3d(x0_, y0_, z_lo_);
  grid.hi = Vector3d(x0_ + nx_ * cell_, y0_ + ny_ * cell_, z_hi_);
  double t0 = t_min, t1 = t_best;
  if (!grid.clip(origin, inv_dir, t0, t1)) return;

  const Vector3d p = origin + t0 * dir;
  int i = std::clamp(static_cast<int>(std::floor((p.x() - x0_) / cell_)), 0, nx_ - 1);
  int j = std::clamp(static_cast<int>(std::floor((p.y() - y0_) / cell_)), 0, ny_ - 1);
  const int step_i = dir.x() > 0 ? 1 : -1;
  const int step_j = dir.y() > 0 ? 1 : -1;
  const double inf = std::numeric_limits<double>::infinity();
  const double dt_x = dir.x() != 0.0 ? cell_ / std::abs(dir.x()) : inf;
  const double dt_y = dir.y() != 0.0 ? cell_ / std::abs(dir.y()) : inf;
  double next_x = dir.x() != 0.0 ? (x0_ + (i + (step_i > 0 ? 1 : 0)) * cell_ - origin.x()) / dir.x() : inf;
  double next_y = dir.y() != 0.0 ? (y0_ + (j + (step_j > 0 ? 1 : 0)) * cell_ - origin.y()) / dir.y() : inf;
  for (;;) {
    const std::size_t c = static_cast<std::size_t>(j) * nx_ + i;
    for (std::int32_t k = cell_start_[c]; k < cell_start_[c + 1]; ++k) {
      test_shape(cell_items_[static_cast<std::size_t>(k)], origin, dir, inv_dir, t_min, t_best, best);
    }
    const double t_exit = std::min(next_x, next_y);
    // A hit inside this cell cannot be beaten by anything in later cells.
    if (t_best <= t_exit || t_exit >= t1) break;
    if (next_x < next_y) {
      i += step_i;
      if (i < 0 || i >= nx_) break;
      next_x += dt_x;
    } else {
      j += step_j;
      if (j < 0 || j >= ny_) break;
      next_y += dt_y;
    }
  }
}

std::optional<RayHit> RayCaster::cast(const Vector3d& origin, const Vector3d& dir, double t_min,
                                      double t_max) const {
  std::optional<RayHit> best;
  double t_best = t_max;
  cast_shapes(origin, dir, t_min, t_best, best);
  if (ground_) {
    if (auto hit = ground_->intersect(origin, dir, t_min, t_best)) {
      best = RayHit{hit->t, hit->normal, -1, -1, -1};
    }
  }
  return best;
}

}  // namespace sceneflow::sim
