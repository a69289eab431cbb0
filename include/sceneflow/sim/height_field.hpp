#pragma once
/// The ground: a regular grid of heights, each cell split into two triangles
/// along its (0,0)-(1,1) diagonal, so that the surface is piecewise planar and
/// a ray meets it exactly.

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "sceneflow/sim/shapes.hpp"

namespace sceneflow::sim {

class HeightField {
 public:
  HeightField() = default;
  /// `heights` holds (nx+1)*(ny+1) vertex heights, row-major in y then x:
  /// heights[j*(nx+1)+i] is the height at (x0 + i*cell, y0 + j*cell).
  /// Throws core::ConfigError when the sizes disagree or cell <= 0.
  HeightField(double x0, double y0, double cell, int nx, int ny, std::vector<double> heights);

  bool empty() const { return nx_ == 0 || ny_ == 0; }
  double x0() const { return x0_; }
  double y0() const { return y0_; }
  double x1() const { return x0_ + cell_ * nx_; }
  double y1() const { return y0_ + cell_ * ny_; }
  double cell() const { return cell_; }
  double min_height() const { return min_h_; }
  double max_height() const { return max_h_; }
  bool contains(double x, double y) const { return x >= x0_ && x <= x1() && y >= y0_ && y <= y1(); }

  /// Height of the triangulated surface at (x, y); (x, y) is clamped to the grid.
  double height(double x, double y) const;

  /// Nearest hit with t in (t_min, t_max) of origin + t * dir (world frame);
  /// the normal faces the ray. Rays leaving the grid's footprint miss.
  std::optional<SurfaceHit> intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double t_min,
                                      double t_max) const;

 private:
  double vertex(int i, int j) const { return heights_[static_cast<std::size_t>(j) * (nx_ + 1) + i]; }
  std::optional<SurfaceHit> intersect_cell(int i, int j, const Eigen::Vector3d& origin, const Eigen::Vector3d& dir,
                                           double t_in, double t_out) const;

  double x0_ = 0, y0_ = 0, cell_ = 1;
  int nx_ = 0, ny_ = 0;
  std::vector<double> heights_;
  std::vector<double> cell_min_, cell_max_;  // per cell, for skipping cells the ray passes above
  double min_h_ = 0, max_h_ = 0;
};

}  // namespace sceneflow::sim
