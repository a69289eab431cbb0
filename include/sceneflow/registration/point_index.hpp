#pragma once
/// A kd-tree over a point cloud for nearest-neighbour and radius queries, built once and shared by ICP runs
/// and the cluster refinement, which query the same frame-2 cloud many times.

#include <cstdint>
#include <memory>
#include <vector>

#include "sceneflow/core/point_cloud.hpp"

namespace sceneflow::registration {

class PointIndex {
 public:
  /// Copies `points` [M,3] and indexes them.
  explicit PointIndex(core::Points points);
  ~PointIndex();
  PointIndex(PointIndex&&) noexcept;
  PointIndex& operator=(PointIndex&&) noexcept;

  const core::Points& points() const { return points_; }
  std::int64_t size() const { return points_.rows(); }

  /// The nearest indexed point of `query`: its index and squared distance; index -1 when the index is empty.
  struct Neighbour {
    std::int64_t index = -1;
    float dist2 = 0.0f;
  };
  Neighbour nearest(const float query[3]) const;

  /// The indices of the (up to) k nearest indexed points of `query`, nearest first.
  void nearest(const float query[3], int k, std::vector<std::int64_t>& out) const;

  /// Indices of every indexed point within `radius` (inclusive) of `query`, in no particular order.
  void within(const float query[3], float radius, std::vector<std::int64_t>& out) const;

 private:
  struct Tree;
  core::Points points_;
  std::unique_ptr<Tree> tree_;
};

/// The unit surface normal at indexed point i: the direction of least spread of its `neighbours` nearest
/// indexed points (PCA). False where they are not a surface: spread in one direction only (the points of one
/// scan ring, a line), or not flat in the third. `scratch` holds the neighbour indices between calls.
bool fit_surface_normal(const PointIndex& index, std::int64_t i, int neighbours, std::vector<std::int64_t>& scratch,
                        Eigen::Vector3d& normal);

}  // namespace sceneflow::registration
