#include "sceneflow/registration/fit_quality.hpp"

#include "sceneflow/registration/subsample.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <optional>
#include <cstdio>
#include <vector>

namespace sceneflow::registration {

RegistrationFit registration_fit(const core::Points& source, const PointIndex& target, const RigidMotion& motion,
                                 const FitQualityOptions& options, SurfaceNormals* normals) {
  RegistrationFit fit;
  fit.source_points = source.rows();
  if (source.rows() == 0 || target.size() == 0) return fit;
  const core::Points moved = motion.apply(subsample(source, options.max_points));
  const Eigen::Index rows = moved.rows();
  const double limit2 = options.inlier_distance * options.inlier_distance;
  // Each point's match in parallel, their normals fitted in parallel, then summed in point order: the same fit on
  // any number of threads.
  std::vector<std::int64_t> match(static_cast<std::size_t>(rows), -1);
  std::vector<float> dist2(static_cast<std::size_t>(rows), 0.f);
#pragma omp parallel for schedule(dynamic, 256) if (rows > 2048)
  for (Eigen::Index i = 0; i < rows; ++i) {
    const float query[3] = {moved(i, 0), moved(i, 1), moved(i, 2)};
    const PointIndex::Neighbour nearest = target.nearest(query, limit2);
    match[static_cast<std::size_t>(i)] = nearest.index;
    dist2[static_cast<std::size_t>(i)] = nearest.dist2;
  }
  std::vector<std::int64_t> matched;
  for (const std::int64_t m : match) {
    if (m >= 0) matched.push_back(m);
  }
  std::optional<SurfaceNormals> own;
  if (normals == nullptr || !normals->fits(target, options.normal_neighbours)) {
    normals = &own.emplace(target, options.normal_neighbours);
  }
  normals->prepare(matched);
  std::int64_t inliers = 0, with_normal = 0;
  double sum2 = 0;
  Eigen::Matrix3d surface = Eigen::Matrix3d::Zero();
  for (std::size_t k = 0; k < match.size(); ++k) {
    if (match[k] < 0) continue;
    ++inliers;
    sum2 += dist2[k];
    if (const Eigen::Vector3d* n = normals->at(match[k])) {
      surface.noalias() += *n * n->transpose();
      ++with_normal;
    }
  }
  fit.inlier_share = static_cast<double>(inliers) / static_cast<double>(rows);
  fit.rmse = inliers > 0 ? std::sqrt(sum2 / static_cast<double>(inliers)) : 0.0;
  if (with_normal > 0) {
    surface /= static_cast<double>(with_normal);
    fit.constraint = surface.diagonal();
    fit.weakest = std::max(0.0, Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(surface).eigenvalues()(0));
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
