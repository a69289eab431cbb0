#pragma once
/// A snapshot of the world at one instant, ready for ray casting: every
/// primitive in world coordinates, bucketed in a uniform 2D grid over x-y
/// (driving worlds are flat and wide, so a 2D grid prunes almost as well as a
/// BVH at a fraction of the build cost), plus an optional height-field ground.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "sceneflow/sim/height_field.hpp"
#include "sceneflow/sim/shapes.hpp"

namespace sceneflow::sim {

/// A primitive placed in the world at the snapshot's instant.
struct PosedShape {
  Shape shape;                                              ///< `shape.pose` is not used here
  Eigen::Isometry3d world_from_shape = Eigen::Isometry3d::Identity();
  std::int32_t object = -1;                                 ///< owner (index into the scene's objects)
  std::int32_t part = 0;                                    ///< which of its owner's shapes
};

/// The nearest surface along a ray.
struct RayHit {
  double t = 0.0;                                       ///< distance along the unit direction
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();   ///< world frame, facing the ray origin
  std::int32_t shape = -1;                             ///< index into the snapshot's shapes; -1: ground
  std::int32_t object = -1;                            ///< owner object; -1: the height-field ground
  std::int32_t part = -1;                              ///< the owner's shape index; -1: the ground
};

class RayCaster {
 public:
  /// `ground` may be null (no height field). `cell_size` is the grid's cell
  /// edge in metres (> 0).
  RayCaster(std::vector<PosedShape> shapes, std::shared_ptr<const HeightField> ground, double cell_size = 4.0);

  /// Nearest hit of origin + t * dir for t in (t_min, t_max); `dir` must have
  /// unit length so that t is a distance.
  std::optional<RayHit> cast(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double t_min,
                             double t_max) const;

  const std::vector<PosedShape>& shapes() const { return shapes_; }
  const HeightField* ground() const { return ground_.get(); }

 private:
  struct Prepared {
    Eigen::Matrix3d shape_from_world_r;
    Eigen::Vector3d world_t;
    Aabb bounds;
  };
  void cast_shapes(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double t_min, double& t_best,
                   std::optional<RayHit>& best) const;
  void test_shape(std::int32_t s, const Eigen::Vector3d& origin, const Eigen::Vector3d& dir,
                  const Eigen::Vector3d& inv_dir, double t_min, double& t_best, std::optional<RayHit>& best) const;

  std::vector<PosedShape> shapes_;
  std::vector<Prepared> prepared_;
  std::vector<std::int32_t> unbounded_;  // shapes too large for the grid, tested for every ray
  std::shared_ptr<const HeightField> ground_;
  // Grid over [x0, x0 + nx*cell] x [y0, y0 + ny*cell]; CSR lists of shape indices.
  double x0_ = 0, y0_ = 0, cell_ = 4;
  int nx_ = 0, ny_ = 0;
  double z_lo_ = 0, z_hi_ = 0;
  std::vector<std::int32_t> cell_start_;
  std::vector<std::int32_t> cell_items_;
};

}  // namespace sceneflow::sim
