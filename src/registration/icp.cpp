#include "sceneflow/registration/icp.hpp"

#include <algorithm>
#include <cmath>
#include <nanoflann.hpp>
#include <vector>

namespace sceneflow::registration {

namespace {

// nanoflann's dataset interface over an [M,3] row-major cloud.
struct CloudAdaptor {
  const core::Points& points;
  std::size_t kdtree_get_point_count() const { return static_cast<std::size_t>(points.rows()); }
  float kdtree_get_pt(std::size_t i, std::size_t dim) const {
    return points(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(dim));
  }
  template <class Box>
  bool kdtree_get_bbox(Box&) const {
    return false;
  }
};

using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, CloudAdaptor>, CloudAdaptor, 3,
                                                 std::uint32_t>;

}  // namespace

RigidMotion icp_rigid_motion(const core::Points& source, const core::Points& target, const IcpOptions& o) {
  RigidMotion motion;
  if (source.rows() == 0 || target.rows() == 0) return motion;
  const CloudAdaptor adaptor{target};
  const Tree tree(3, adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(16));
  double limit = o.initial_distance;
  std::vector<std::int64_t> matched_source, matched_target;
  for (int iteration = 0; iteration < o.max_iterations; ++iteration) {
    const core::Points moved = motion.apply(source);
    matched_source.clear();
    matched_target.clear();
    const double limit2 = limit * limit;
    for (Eigen::Index i = 0; i < moved.rows(); ++i) {
      std::uint32_t index = 0;
      float dist2 = 0;
      const float query[3] = {moved(i, 0), moved(i, 1), moved(i, 2)};
      if (tree.knnSearch(query, 1, &index, &dist2) == 1 && dist2 <= limit2) {
        matched_source.push_back(i);
        matched_target.push_back(index);
      }
    }
    if (matched_source.size() < 3) break;
    const RigidMotion next =
        fit_rigid_motion(core::select_rows(source, matched_source), core::select_rows(target, matched_target));
    // Largest displacement of a source point between the old and new estimate.
    const double change = (next.apply(source) - moved).rowwise().norm().maxCoeff();
    motion = next;
    const bool final_limit = limit <= o.final_distance;
    limit = std::max(o.final_distance, limit * o.shrink);
    if (final_limit && change < o.tolerance) break;
  }
  return motion;
}

}  // namespace sceneflow::registration
