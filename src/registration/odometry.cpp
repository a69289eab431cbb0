#include "sceneflow/registration/odometry.hpp"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>

#include "sceneflow/core/error.hpp"
#include "sceneflow/core/voxel_key.hpp"
#include "sceneflow/registration/icp.hpp"
#include "sceneflow/registration/point_index.hpp"

namespace sceneflow::registration {

namespace {

constexpr double kPi = 3.14159265358979323846;

using core::VoxelHash;
using core::VoxelKey;

VoxelKey key_of(const Eigen::Vector3d& p, double size) { return core::voxel_of(p.x(), p.y(), p.z(), size); }

// One point per voxel of side `size`: the first of the voxel's points (KISS-ICP keeps a real point, not a
// centroid, so that thin structures stay where they are).
std::vector<Eigen::Vector3d> downsample(const std::vector<Eigen::Vector3d>& points, double size) {
  std::unordered_map<VoxelKey, std::size_t, VoxelHash> first;
  first.reserve(points.size());
  std::vector<Eigen::Vector3d> out;
  for (const Eigen::Vector3d& p : points) {
    if (first.emplace(key_of(p, size), out.size()).second) out.push_back(p);
  }
  return out;
}

Eigen::Vector3d apply(const Eigen::Matrix4d& m, const Eigen::Vector3d& p) {
  return m.topLeftCorner<3, 3>() * p + m.topRightCorner<3, 1>();
}

}  // namespace

struct Odometry::VoxelMap {
  double size;
  int max_points;
  std::unordered_map<VoxelKey, std::vector<Eigen::Vector3d>, VoxelHash> voxels;

  void add(const std::vector<Eigen::Vector3d>& points) {
    for (const Eigen::Vector3d& p : points) {
      std::vector<Eigen::Vector3d>& v = voxels[key_of(p, size)];
      if (static_cast<int>(v.size()) < max_points) v.push_back(p);
    }
  }

  void crop(const Eigen::Vector3d& centre, double range) {
    for (auto it = voxels.begin(); it != voxels.end();) {
      if ((it->second.front() - centre).squaredNorm() > range * range) {
        it = voxels.erase(it);
      } else {
        ++it;
      }
    }
  }

  // The nearest map point of `q` among its voxel and the 26 around it; false when there is none.
  bool nearest(const Eigen::Vector3d& q, Eigen::Vector3d& best, double& best2) const {
    const VoxelKey k = key_of(q, size);
    best2 = std::numeric_limits<double>::max();
    for (std::int64_t dx = -1; dx <= 1; ++dx) {
      for (std::int64_t dy = -1; dy <= 1; ++dy) {
        for (std::int64_t dz = -1; dz <= 1; ++dz) {
          const auto it = voxels.find({k.x + dx, k.y + dy, k.z + dz});
          if (it == voxels.end()) continue;
          for (const Eigen::Vector3d& p : it->second) {
            const double d2 = (p - q).squaredNorm();
            if (d2 < best2) {
              best2 = d2;
              best = p;
            }
          }
        }
      }
    }
    return best2 < std::numeric_limits<double>::max();
  }
};

std::vector<double> azimuth_times(const core::Points& points) {
  std::vector<double> t(static_cast<std::size_t>(points.rows()));
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    const double yaw = -std::atan2(static_cast<double>(points(i, 1)), static_cast<double>(points(i, 0)));
    t[static_cast<std::size_t>(i)] = std::clamp(0.5 * (yaw / kPi + 1.0), 0.0, std::nextafter(1.0, 0.0));
  }
  return t;
}

core::Points deskew(const core::Points& points, const std::vector<double>& times, const Eigen::Matrix4d& motion) {
  if (times.size() != static_cast<std::size_t>(points.rows())) {
    throw core::Error("deskew: " + std::to_string(times.size()) + " times for " + std::to_string(points.rows()) +
                      " points");
  }
  core::Points out(points.rows(), 3);
  const Eigen::AngleAxisd turn(Eigen::Matrix3d(motion.topLeftCorner<3, 3>()));
  const Eigen::Vector3d shift = motion.topRightCorner<3, 1>();
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    const double s = times[static_cast<std::size_t>(i)] - 0.5;
    const Eigen::Vector3d p = points.row(i).transpose().cast<double>();
    out.row(i) = (Eigen::AngleAxisd(turn.angle() * s, turn.axis()) * p + s * shift).transpose().cast<float>();
  }
  return out;
}

Odometry::Odometry(OdometryOptions options) : options_(options), map_(std::make_unique<VoxelMap>()) {
  if (!(options_.voxel_size > 0) || !(options_.max_range > options_.min_range) || options_.min_range < 0 ||
      options_.max_points_per_voxel < 1 || !(options_.source_voxel > 0) || !(options_.initial_threshold > 0) || options_.max_iterations < 1) {
    throw core::Error("odometry: voxel size, ranges, points per voxel, threshold or iterations out of range");
  }
  map_->size = options_.voxel_size;
  map_->max_points = options_.max_points_per_voxel;
}

Odometry::~Odometry() = default;
Odometry::Odometry(Odometry&&) noexcept = default;
Odometry& Odometry::operator=(Odometry&&) noexcept = default;

core::Points Odometry::map_points() const {
  std::size_t n = 0;
  for (const auto& v : map_->voxels) n += v.second.size();
  core::Points out(static_cast<Eigen::Index>(n), 3);
  Eigen::Index r = 0;
  for (const auto& v : map_->voxels) {
    for (const Eigen::Vector3d& p : v.second) out.row(r++) = p.transpose().cast<float>();
  }
  return out;
}

OdometryStep Odometry::register_sweep(const core::Points& sweep) { return accept(locate(sweep)); }

void Odometry::index_map() {
  if (!map_index_) map_index_ = std::make_unique<PointIndex>(map_points());
}

Odometry::Located Odometry::locate(const core::Points& sweep) {
  const Eigen::Matrix4d last = poses_.empty() ? Eigen::Matrix4d::Identity() : poses_.back();
  const Eigen::Matrix4d velocity =
      poses_.size() >= 2 ? Eigen::Matrix4d(poses_[poses_.size() - 2].inverse() * last) : Eigen::Matrix4d::Identity();
  const Eigen::Matrix4d initial = last * velocity;

  const core::Points points = options_.deskew && poses_.size() >= 2 ? deskew(sweep, azimuth_times(sweep), velocity) : sweep;
  std::vector<Eigen::Vector3d> cropped;
  cropped.reserve(static_cast<std::size_t>(points.rows()));
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    const Eigen::Vector3d p = points.row(i).transpose().cast<double>();
    const double r = p.norm();
    if (std::isfinite(r) && r >= options_.min_range && r <= options_.max_range) cropped.push_back(p);
  }
  const std::vector<Eigen::Vector3d> frame = downsample(cropped, 0.5 * options_.voxel_size);
  const std::vector<Eigen::Vector3d> source = downsample(frame, options_.source_voxel * options_.voxel_size);

  Located out;
  OdometryStep& step = out.step;
  step.source_points = static_cast<std::int64_t>(source.size());
  double sse = 0;
  for (double d2 : deviations2_) sse += d2;
  step.sigma = deviations2_.empty() ? options_.initial_threshold : std::sqrt(sse / static_cast<double>(deviations2_.size()));

  Eigen::Matrix4d pose = initial;
  if (!poses_.empty() && !map_->voxels.empty() && !source.empty()) {
    // Robust point-to-plane ICP (icp.hpp) onto the map from the prediction, its correspondence limit shrinking
    // from 3σ to the final distance, so that the motion the prediction missed is caught and moving objects end
    // up outside the limit.
    core::Points src(static_cast<Eigen::Index>(source.size()), 3);
    for (std::size_t i = 0; i < source.size(); ++i) src.row(static_cast<Eigen::Index>(i)) = source[i].transpose().cast<float>();
    index_map();
    const PointIndex& target = *map_index_;
    IcpOptions icp;
    icp.metric = IcpMetric::kPointToPlane;
    icp.max_iterations = options_.max_iterations;
    icp.final_distance = std::min(options_.final_distance, 3.0 * step.sigma);
    icp.initial_distance = std::max(icp.final_distance, 3.0 * step.sigma);
    icp.tolerance = options_.convergence;
    const RigidMotion found = icp_rigid_motion(src, target, icp, RigidMotion::from_matrix(initial));
    pose = found.matrix();
    const core::Points moved = found.apply(src);
    for (Eigen::Index i = 0; i < moved.rows(); ++i) {
      if (target.nearest(moved.row(i).data()).dist2 <= icp.final_distance * icp.final_distance) ++step.correspondences;
    }
    // The adaptive threshold learns how far the constant-velocity prediction was off, from sweeps that moved.
    const Eigen::Matrix4d deviation = initial.inverse() * pose;
    const double theta = Eigen::AngleAxisd(Eigen::Matrix3d(deviation.topLeftCorner<3, 3>())).angle();
    const double error = deviation.topRightCorner<3, 1>().norm() + 2.0 * options_.max_range * std::sin(theta / 2.0);
    if ((last.inverse() * pose).topRightCorner<3, 1>().norm() > options_.min_motion) out.deviation2 = error * error;
  }
  step.pose = pose;
  out.world.reserve(frame.size());
  for (const Eigen::Vector3d& p : frame) out.world.push_back(apply(pose, p));
  return out;
}

OdometryStep Odometry::accept(Located located) {
  if (located.deviation2) deviations2_.push_back(*located.deviation2);
  poses_.push_back(located.step.pose);
  map_->add(located.world);
  map_->crop(located.step.pose.topRightCorner<3, 1>(), options_.max_range);
  map_index_.reset();
  return located.step;
}

}  // namespace sceneflow::registration
