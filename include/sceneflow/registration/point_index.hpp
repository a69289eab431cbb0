#pragma once
/// A kd-tree over a point cloud for nearest-neighbour and radius queries, built once and shared by ICP runs
/// and the cluster refinement, which query the same frame-2 cloud many times.

#include <algorithm>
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

  /// nearest(query) where its squared distance is at most `max_dist2`, else index -1: the same point, found
  /// sooner, for the search never enters a subtree beyond the bound (ICP's correspondence limit, or the distance to
  /// last iteration's match, which the nearest point cannot exceed).
  Neighbour nearest(const float query[3], double max_dist2) const;

  /// The indices of the (up to) k nearest indexed points of `query`, nearest first.
  void nearest(const float query[3], int k, std::vector<std::int64_t>& out) const;

  /// Indices of every indexed point within `radius` (inclusive) of `query`, in no particular order.
  void within(const float query[3], float radius, std::vector<std::int64_t>& out) const;

 private:
  struct Tree;
  core::Points points_;
  std::unique_ptr<Tree> tree_;
};

/// Surface normals of an index's points (fit_surface_normal), fitted on first use and kept: ICP matches the same
/// target points again and again, most of a sweep is never matched, and the fit quality asks for the same ones
/// once more. Holds a reference to the index, which must outlive it.
class SurfaceNormals {
 public:
  SurfaceNormals(const PointIndex& index, int neighbours);

  const PointIndex& index() const { return index_; }
  int neighbours() const { return neighbours_; }
  /// Whether these are the normals of `index` fitted to `neighbours` points (at least 3), as a caller asks them.
  bool fits(const PointIndex& index, int neighbours) const {
    return &index_ == &index && neighbours_ == std::max(3, neighbours);
  }

  /// Fits the normals of `indices` not fitted yet, in parallel.
  void prepare(const std::vector<std::int64_t>& indices);

  /// The unit normal at indexed point i, fitting it first where needed (one thread at a time), or nullptr where
  /// its neighbourhood is not a surface.
  const Eigen::Vector3d* at(std::int64_t i);

 private:
  enum State : unsigned char { kUnknown, kPending, kSurface, kNoSurface };

  const PointIndex& index_;
  int neighbours_;
  std::vector<State> state_;
  std::vector<Eigen::Vector3d> normals_;
  std::vector<std::int64_t> found_;
};

/// The unit surface normal at indexed point i: the direction of least spread of its `neighbours` nearest
/// indexed points (PCA). False where they are not a surface: spread in one direction only (the points of one
/// scan ring, a line), or not flat in the third. `scratch` holds the neighbour indices between calls.
bool fit_surface_normal(const PointIndex& index, std::int64_t i, int neighbours, std::vector<std::int64_t>& scratch,
                        Eigen::Vector3d& normal);

}  // namespace sceneflow::registration
