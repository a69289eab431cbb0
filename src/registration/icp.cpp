#include "sceneflow/registration/icp.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <unordered_map>
#include <cmath>
#include <optional>
#include <vector>

#include "sceneflow/core/error.hpp"
#include "sceneflow/core/voxel_key.hpp"

namespace sceneflow::registration {

IcpMetric parse_icp_metric(const std::string& text, const std::string& key) {
  if (text == "point-to-point") return IcpMetric::kPointToPoint;
  if (text == "point-to-plane") return IcpMetric::kPointToPlane;
  throw core::ConfigError(key, "unknown ICP metric '" + text + "' (expected point-to-point or point-to-plane)");
}

std::string to_string(IcpMetric metric) {
  return metric == IcpMetric::kPointToPlane ? "point-to-plane" : "point-to-point";
}

namespace {

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

// One Gauss-Newton step of point-to-plane ICP (point-to-point for pairs without a normal), linearised at the
// moved source points: the update (ΔR, Δt) with ΔR·p + Δt ≈ q, applied after `motion`.
RigidMotion plane_step(const core::Points& moved, const core::Points& target, const std::vector<std::int64_t>& source,
                       const std::vector<std::int64_t>& matched, SurfaceNormals& normals, const RigidMotion& motion,
                       double sigma) {
  const double s2 = sigma * sigma;
  // Geman-McClure weights (iteratively reweighted least squares): 1 at r = 0, 1/4 at r = σ.
  const auto weight = [s2](double r2) { return s2 > 0 ? s2 * s2 / ((s2 + r2) * (s2 + r2)) : 1.0; };
  Eigen::Matrix<double, 6, 6> a = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> b = Eigen::Matrix<double, 6, 1>::Zero();
  // Linearise about the centroid of the matches: better conditioned than about the sensor.
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const std::int64_t i : source) centre += moved.row(i).transpose().cast<double>();
  centre /= static_cast<double>(source.size());
  for (std::size_t k = 0; k < source.size(); ++k) {
    const Eigen::Vector3d p = moved.row(source[k]).transpose().cast<double>() - centre;
    const Eigen::Vector3d q = target.row(matched[k]).transpose().cast<double>() - centre;
    // p + ω×p + Δt = p − [p]×ω + Δt.
    if (const Eigen::Vector3d* n = normals.at(matched[k])) {
      Eigen::Matrix<double, 6, 1> j;
      j << p.cross(*n), *n;
      const double r = n->dot(p - q);
      const double w = weight(r * r);
      a.noalias() += w * j * j.transpose();
      b.noalias() += w * j * r;
    } else {
      Eigen::Matrix<double, 3, 6> j;
      j << -skew(p), Eigen::Matrix3d::Identity();
      const double w = weight((p - q).squaredNorm());
      a.noalias() += w * j.transpose() * j;
      b.noalias() += w * j.transpose() * (p - q);
    }
  }
  // A whisper of damping keeps directions the scene does not constrain (a straight tunnel) where they were.
  a.diagonal().array() += 1e-9 * std::max(1.0, a.trace());
  const Eigen::Matrix<double, 6, 1> x = a.ldlt().solve(-b);
  if (!x.allFinite()) return motion;
  const Eigen::Vector3d omega = x.head<3>();
  const double angle = omega.norm();
  const Eigen::Matrix3d dr =
      angle > 0 ? Eigen::AngleAxisd(angle, omega / angle).toRotationMatrix() : Eigen::Matrix3d::Identity();
  // About the centroid c: x ↦ ΔR·(x − c) + c + Δt.
  const Eigen::Vector3d dt = x.tail<3>() + centre - dr * centre;
  RigidMotion next;
  next.rotation = (dr * motion.rotation.cast<double>()).cast<float>();
  next.translation = (dr * motion.translation.cast<double>() + dt).cast<float>();
  return next;
}

}  // namespace

core::Points voxel_centroids(const core::Points& points, double size) {
  std::unordered_map<core::VoxelKey, std::int64_t, core::VoxelHash> slot;
  slot.reserve(static_cast<std::size_t>(points.rows()));
  std::vector<Eigen::Vector3d> sums;
  std::vector<std::int64_t> counts;
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    const core::VoxelKey key = core::voxel_of(points(i, 0), points(i, 1), points(i, 2), size);
    const auto [it, added] = slot.emplace(key, static_cast<std::int64_t>(sums.size()));
    if (added) {
      sums.emplace_back(Eigen::Vector3d::Zero());
      counts.push_back(0);
    }
    sums[static_cast<std::size_t>(it->second)] += points.row(i).transpose().cast<double>();
    ++counts[static_cast<std::size_t>(it->second)];
  }
  core::Points out(static_cast<Eigen::Index>(sums.size()), 3);
  for (std::size_t k = 0; k < sums.size(); ++k) {
    out.row(static_cast<Eigen::Index>(k)) = (sums[k] / static_cast<double>(counts[k])).transpose().cast<float>();
  }
  return out;
}

RigidMotion icp_rigid_motion(const core::Points& source, const core::Points& target, const IcpOptions& o) {
  if (source.rows() == 0 || target.rows() == 0) return RigidMotion();
  const PointIndex tree(target);
  if (o.voxel_size > 0) return icp_rigid_motion(voxel_centroids(source, o.voxel_size), tree, o, RigidMotion());
  return icp_rigid_motion(source, tree, o, RigidMotion());
}

RigidMotion icp_rigid_motion(const core::Points& source, const PointIndex& tree, const IcpOptions& o,
                             const RigidMotion& initial, SurfaceNormals* surface_normals) {
  RigidMotion motion = initial;
  if (source.rows() == 0 || tree.size() == 0) return motion;
  const core::Points& target = tree.points();
  // Only point-to-plane needs normals: the cluster refinement runs point-to-point ICP hundreds of times
  // against one large target, and must not allocate target-sized arrays each time.
  std::optional<SurfaceNormals> own;
  SurfaceNormals* normals = nullptr;
  if (o.metric == IcpMetric::kPointToPlane) {
    const bool shared = surface_normals != nullptr && surface_normals->fits(tree, o.normal_neighbours);
    normals = shared ? surface_normals : &own.emplace(tree, o.normal_neighbours);
  }
  double limit = o.initial_distance;
  if (o.metric == IcpMetric::kPointToPlane) {
    // Point-to-plane has a narrow basin: a pair on a wall along the motion fits whatever the motion along it,
    // so robust weights would keep the offsets that matter at zero weight. Point-to-point finds the basin.
    IcpOptions coarse = o;
    coarse.metric = IcpMetric::kPointToPoint;
    motion = icp_rigid_motion(source, tree, coarse, initial);
    limit = o.final_distance;
  }
  std::vector<std::int64_t> matched_source, matched_target;
  // Each source point's match of the last iteration (-1: none): the nearest point now is at most as far as it.
  std::vector<std::int64_t> nearest(static_cast<std::size_t>(source.rows()), -1);
  for (int iteration = 0; iteration < o.max_iterations; ++iteration) {
    const core::Points moved = motion.apply(source);
    matched_source.clear();
    matched_target.clear();
    const double limit2 = limit * limit;
    // The nearest-neighbour queries are most of ICP's time, and independent: in parallel over the cores (a cluster's
    // few hundred points stay on one), gathered in source order so the fit is the same on any number of threads.
    const Eigen::Index rows = moved.rows();
#pragma omp parallel for schedule(dynamic, 256) if (rows > 2048)
    for (Eigen::Index i = 0; i < rows; ++i) {
      const float query[3] = {moved(i, 0), moved(i, 1), moved(i, 2)};
      std::int64_t& match = nearest[static_cast<std::size_t>(i)];
      // The search is bounded by the limit and by the distance to the last match, so it visits only the
      // subtrees near the point; the point it finds is the nearest one, as an unbounded search would find.
      double within = limit2;
      if (match >= 0) {
        const double last = (moved.row(i) - target.row(match)).squaredNorm();
        within = std::min(within, last * (1 + 1e-5) + 1e-12);  // the slack covers the search's own rounding
      }
      PointIndex::Neighbour n = tree.nearest(query, within);
      if (n.index < 0 && within < limit2) n = tree.nearest(query, limit2);  // rounding left the last match out
      match = n.index;
    }
    for (Eigen::Index i = 0; i < rows; ++i) {
      if (nearest[static_cast<std::size_t>(i)] < 0) continue;
      matched_source.push_back(i);
      matched_target.push_back(nearest[static_cast<std::size_t>(i)]);
    }
    if (matched_source.size() < 3) break;
    if (normals) normals->prepare(matched_target);
    const RigidMotion next =
        o.metric == IcpMetric::kPointToPlane
            ? plane_step(moved, target, matched_source, matched_target, *normals, motion, o.robust_scale)
            : fit_rigid_motion(core::select_rows(source, matched_source), core::select_rows(target, matched_target));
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
