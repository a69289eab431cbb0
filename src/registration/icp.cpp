#include "sceneflow/registration/icp.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace sceneflow::registration {

RigidMotion icp_rigid_motion(const core::Points& source, const core::Points& target, const IcpOptions& o) {
  if (source.rows() == 0 || target.rows() == 0) return RigidMotion();
  return icp_rigid_motion(source, PointIndex(target), o, RigidMotion());
}

RigidMotion icp_rigid_motion(const core::Points& source, const PointIndex& tree, const IcpOptions& o,
                             const RigidMotion& initial) {
  RigidMotion motion = initial;
  if (source.rows() == 0 || tree.size() == 0) return motion;
  const core::Points& target = tree.points();
  double limit = o.initial_distance;
  std::vector<std::int64_t> matched_source, matched_target;
  for (int iteration = 0; iteration < o.max_iterations; ++iteration) {
    const core::Points moved = motion.apply(source);
    matched_source.clear();
    matched_target.clear();
    const double limit2 = limit * limit;
    for (Eigen::Index i = 0; i < moved.rows(); ++i) {
      const float query[3] = {moved(i, 0), moved(i, 1), moved(i, 2)};
      const PointIndex::Neighbour n = tree.nearest(query);
      if (n.index >= 0 && n.dist2 <= limit2) {
        matched_source.push_back(i);
        matched_target.push_back(n.index);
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
