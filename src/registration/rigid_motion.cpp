#include "sceneflow/registration/rigid_motion.hpp"

#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>

#include "sceneflow/core/error.hpp"

namespace sceneflow::registration {

core::Points RigidMotion::apply(const core::Points& points) const {
  return ((points * rotation.transpose()).rowwise() + translation.transpose()).eval();
}

RigidMotion RigidMotion::inverse() const {
  RigidMotion out;
  out.rotation = rotation.transpose();
  out.translation = -(out.rotation * translation);
  return out;
}

Eigen::Matrix4d RigidMotion::matrix() const {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = rotation.cast<double>();
  m.topRightCorner<3, 1>() = translation.cast<double>();
  return m;
}

RigidMotion RigidMotion::from_matrix(const Eigen::Matrix4d& m) {
  RigidMotion out;
  out.rotation = m.topLeftCorner<3, 3>().cast<float>();
  out.translation = m.topRightCorner<3, 1>().cast<float>();
  return out;
}

RigidMotion fit_rigid_motion(const core::Points& from, const core::Points& to) {
  if (from.rows() != to.rows()) throw core::Error("rigid fit: point counts differ");
  RigidMotion motion;
  if (from.rows() == 0) return motion;
  const Eigen::Vector3d mean_from = from.cast<double>().colwise().mean().transpose();
  const Eigen::Vector3d mean_to = to.cast<double>().colwise().mean().transpose();
  if (from.rows() < 3) {
    motion.translation = (mean_to - mean_from).cast<float>();
    return motion;
  }
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (Eigen::Index i = 0; i < from.rows(); ++i) {
    cov += (from.row(i).transpose().cast<double>() - mean_from) *
           (to.row(i).transpose().cast<double>() - mean_to).transpose();
  }
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(cov, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  d(2, 2) = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0 ? -1.0 : 1.0;  // no reflections
  const Eigen::Matrix3d r = svd.matrixV() * d * svd.matrixU().transpose();
  motion.rotation = r.cast<float>();
  motion.translation = (mean_to - r * mean_from).cast<float>();
  return motion;
}

RobustFit fit_rigid_motion_robust(const core::Points& from, const core::Points& to, const RobustFitOptions& options) {
  if (from.rows() != to.rows()) throw core::Error("rigid fit: point counts differ");
  const Eigen::Index n = from.rows();
  RobustFit fit;
  fit.motion = fit_rigid_motion(from, to);
  fit.inlier.assign(static_cast<std::size_t>(n), 1);
  if (n < 3) return fit;
  std::vector<float> residual(static_cast<std::size_t>(n));
  std::vector<float> sorted;
  std::vector<std::int64_t> rows;
  for (int round = 0; round < options.max_rounds; ++round) {
    const core::Points moved = fit.motion.apply(from);
    for (Eigen::Index i = 0; i < n; ++i) residual[static_cast<std::size_t>(i)] = (moved.row(i) - to.row(i)).norm();
    float median = 0.0f;
    if (options.median_factor > 0) {
      sorted = residual;
      const auto mid = sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2);
      std::nth_element(sorted.begin(), mid, sorted.end());
      median = *mid;
    }
    const float threshold = std::clamp(options.median_factor * median, options.min_threshold, options.max_threshold);
    rows.clear();
    bool changed = false;
    for (Eigen::Index i = 0; i < n; ++i) {
      const std::uint8_t in = residual[static_cast<std::size_t>(i)] <= threshold ? 1 : 0;
      changed = changed || in != fit.inlier[static_cast<std::size_t>(i)];
      fit.inlier[static_cast<std::size_t>(i)] = in;
      if (in) rows.push_back(i);
    }
    if (rows.size() < 3 || !changed) break;
    fit.motion = fit_rigid_motion(core::select_rows(from, rows), core::select_rows(to, rows));
  }
  return fit;
}

}  // namespace sceneflow::registration
