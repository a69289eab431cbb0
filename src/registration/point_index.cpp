#include "sceneflow/registration/point_index.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <nanoflann.hpp>

namespace sceneflow::registration {

namespace {

// nanoflann's dataset interface over an [M,3] row-major cloud's buffer (which a moved core::Points keeps, where
// the matrix object itself does not stay).
struct CloudAdaptor {
  const float* data;
  std::size_t rows;
  std::size_t kdtree_get_point_count() const { return rows; }
  float kdtree_get_pt(std::size_t i, std::size_t dim) const { return data[3 * i + dim]; }
  template <class Box>
  bool kdtree_get_bbox(Box&) const {
    return false;
  }
};

// A nanoflann result set for the nearest point within a bound: the bound is its worst distance from the start,
// so nanoflann never enters a subtree beyond it. nanoflann visits a candidate only if it is strictly below
// worstDist(), and its subtree bounds may round up by a few ulps, so the bound is reported with a little slack; the
// caller applies the exact bound to what is found. Among candidates at one distance the first visited stays, as
// in nanoflann's own KNNResultSet, so the point found is nearest(query)'s.
class NearestWithin {
 public:
  explicit NearestWithin(float bound2)
      : worst_(bound2 + bound2 * (16 * std::numeric_limits<float>::epsilon()) + std::numeric_limits<float>::min()) {}
  bool full() const { return true; }
  std::size_t size() const { return index_ >= 0 ? 1 : 0; }
  float worstDist() const { return worst_; }
  bool addPoint(float dist2, std::uint32_t index) {
    if (dist2 < worst_) {
      worst_ = dist2;
      index_ = index;
    }
    return true;
  }
  std::int64_t index() const { return index_; }
  float dist2() const { return worst_; }

 private:
  float worst_;
  std::int64_t index_ = -1;
};

using KdTree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, CloudAdaptor>, CloudAdaptor,
                                                   3, std::uint32_t>;

}  // namespace

struct PointIndex::Tree {
  explicit Tree(const core::Points& points)
      : adaptor{points.data(), static_cast<std::size_t>(points.rows())},
        index(3, adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(16)) {}
  CloudAdaptor adaptor;
  KdTree index;
};

PointIndex::PointIndex(core::Points points) : points_(std::move(points)) {
  if (points_.rows() > 0) tree_ = std::make_unique<Tree>(points_);
}

PointIndex::~PointIndex() = default;
// The tree reads points_'s heap buffer, which moves with it, so a moved index stays valid (PointIndex tests).
PointIndex::PointIndex(PointIndex&&) noexcept = default;
PointIndex& PointIndex::operator=(PointIndex&&) noexcept = default;

PointIndex::Neighbour PointIndex::nearest(const float query[3]) const {
  Neighbour n;
  if (!tree_) return n;
  std::uint32_t index = 0;
  float dist2 = 0.0f;
  if (tree_->index.knnSearch(query, 1, &index, &dist2) == 1) {
    n.index = index;
    n.dist2 = dist2;
  }
  return n;
}

PointIndex::Neighbour PointIndex::nearest(const float query[3], double max_dist2) const {
  Neighbour n;
  if (!tree_ || !(max_dist2 >= 0)) return n;
  // The least float at or above the bound, so that no distance within it is cut off by rounding.
  float bound = static_cast<float>(max_dist2);
  if (static_cast<double>(bound) < max_dist2) bound = std::nextafter(bound, std::numeric_limits<float>::infinity());
  NearestWithin found(bound);
  tree_->index.findNeighbors(found, query, nanoflann::SearchParams());
  if (found.index() >= 0 && static_cast<double>(found.dist2()) <= max_dist2) {
    n.index = found.index();
    n.dist2 = found.dist2();
  }
  return n;
}

void PointIndex::nearest(const float query[3], int k, std::vector<std::int64_t>& out) const {
  out.clear();
  if (!tree_ || k <= 0) return;
  std::vector<std::uint32_t> index(static_cast<std::size_t>(k));
  std::vector<float> dist2(static_cast<std::size_t>(k));
  const std::size_t found = tree_->index.knnSearch(query, static_cast<std::size_t>(k), index.data(), dist2.data());
  out.assign(index.begin(), index.begin() + static_cast<std::ptrdiff_t>(found));
}

void PointIndex::within(const float query[3], float radius, std::vector<std::int64_t>& out) const {
  out.clear();
  if (!tree_) return;
  std::vector<std::pair<std::uint32_t, float>> matches;
  nanoflann::SearchParams params;
  params.sorted = false;
  tree_->index.radiusSearch(query, radius * radius, matches, params);
  out.reserve(matches.size());
  for (const auto& m : matches) out.push_back(m.first);
}

SurfaceNormals::SurfaceNormals(const PointIndex& index, int neighbours)
    : index_(index),
      neighbours_(std::max(3, neighbours)),
      state_(static_cast<std::size_t>(index.size()), kUnknown),
      normals_(static_cast<std::size_t>(index.size())) {}

void SurfaceNormals::prepare(const std::vector<std::int64_t>& indices) {
  std::vector<std::int64_t> todo;
  for (const std::int64_t i : indices) {
    auto& s = state_[static_cast<std::size_t>(i)];
    if (s == kUnknown) {
      s = kPending;
      todo.push_back(i);
    }
  }
  const auto n = static_cast<std::int64_t>(todo.size());
#pragma omp parallel if (n > 512)
  {
    std::vector<std::int64_t> scratch;
#pragma omp for schedule(dynamic, 64)
    for (std::int64_t k = 0; k < n; ++k) {
      const auto i = static_cast<std::size_t>(todo[static_cast<std::size_t>(k)]);
      state_[i] = fit_surface_normal(index_, static_cast<std::int64_t>(i), neighbours_, scratch, normals_[i])
                      ? kSurface
                      : kNoSurface;
    }
  }
}

const Eigen::Vector3d* SurfaceNormals::at(std::int64_t i) {
  const auto k = static_cast<std::size_t>(i);
  if (state_[k] == kUnknown) {
    state_[k] = fit_surface_normal(index_, i, neighbours_, found_, normals_[k]) ? kSurface : kNoSurface;
  }
  return state_[k] == kSurface ? &normals_[k] : nullptr;
}

bool fit_surface_normal(const PointIndex& index, std::int64_t i, int neighbours, std::vector<std::int64_t>& scratch,
                        Eigen::Vector3d& normal) {
  const core::Points& points = index.points();
  const float query[3] = {points(i, 0), points(i, 1), points(i, 2)};
  index.nearest(query, std::max(3, neighbours), scratch);
  if (scratch.size() < 3) return false;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const std::int64_t j : scratch) mean += points.row(j).transpose().cast<double>();
  mean /= static_cast<double>(scratch.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const std::int64_t j : scratch) {
    const Eigen::Vector3d d = points.row(j).transpose().cast<double>() - mean;
    cov += d * d.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  const Eigen::Vector3d lambda = eig.eigenvalues();  // ascending
  if (!(lambda(1) > 0.05 * lambda(2)) || !(lambda(0) < 0.2 * lambda(1))) return false;
  normal = eig.eigenvectors().col(0);
  return true;
}

}  // namespace sceneflow::registration
