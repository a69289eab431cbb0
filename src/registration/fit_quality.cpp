#include "sceneflow/registration/fit_quality.hpp"

#include "sceneflow/registration/subsample.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

namespace sceneflow::registration {

RegistrationFit registration_fit(const core::Points& source, const PointIndex& target, const RigidMotion& motion,
                                 const FitQualityOptions& options) {
  RegistrationFit fit;
  fit.source_points = source.rows();
  if (source.rows() == 0 || target.size() == 0) return fit;
  const core::Points moved = motion.apply(subsample(source, options.max_points));
  std::int64_t measured = 0;
  const double limit2 = options.inlier_distance * options.inlier_distance;
  std::int64_t inliers = 0, with_normal = 0;
  double sum2 = 0;
  Eigen::Matrix3d normals = Eigen::Matrix3d::Zero();
  std::vector<std::int64_t> scratch;
  Eigen::Vector3d n;
  for (Eigen::Index i = 0; i < moved.rows(); ++i) {
    ++measured;
    const float query[3] = {moved(i, 0), moved(i, 1), moved(i, 2)};
    const PointIndex::Neighbour nearest = target.nearest(query);
    if (nearest.index < 0 || nearest.dist2 > limit2) continue;
    ++inliers;
    sum2 += nearest.dist2;
    if (fit_surface_normal(target, nearest.index, options.normal_neighbours, scratch, n)) {
      normals.noalias() += n * n.transpose();
      ++with_normal;
    }
  }
  fit.inlier_share = static_cast<double>(inliers) / static_cast<double>(measured);
  fit.rmse = inliers > 0 ? std::sqrt(sum2 / static_cast<double>(inliers)) : 0.0;
  if (with_normal > 0) {
    normals /= static_cast<double>(with_normal);
    fit.constraint = normals.diagonal();
    fit.weakest = std::max(0.0, Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(normals).eigenvalues()(0));
  }
  return fit;
}

bool is_poor(const RegistrationFit& fit, const FitQualityOptions& options, std::string* why) {
  char text[96];
  if (fit.inlier_share < options.min_inlier_share) {
    std::snprintf(text, sizeof text, "%.0f %% of the points within %.2f m", 100.0 * fit.inlier_share,
                  options.inlier_distance);
  } else if (std::min(fit.constraint.x(), fit.constraint.y()) < options.min_horizontal_constraint) {
    std::snprintf(text, sizeof text, "the surfaces barely constrain %s (%.3f)",
                  fit.constraint.x() < fit.constraint.y() ? "x" : "y", std::min(fit.constraint.x(), fit.constraint.y()));
  } else {
    return false;
  }
  if (why) *why = text;
  return true;
}

}  // namespace sceneflow::registration
