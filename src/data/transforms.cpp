#include "sceneflow/data/transforms.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "sceneflow/core/error.hpp"

namespace sceneflow::data {

namespace {

template <typename Keep>
Indices select_where(const Points& points, Keep keep) {
  Indices out;
  out.reserve(static_cast<std::size_t>(points.rows()));
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    if (keep(points.row(i).transpose())) out.push_back(i);
  }
  return out;
}

// Least-squares plane through the given points: normal = eigenvector of the
// smallest eigenvalue of their covariance.
Plane refit_plane(const Points& points, const Indices& inliers) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (std::int64_t i : inliers) mean += points.row(i).transpose().cast<double>();
  mean /= static_cast<double>(inliers.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (std::int64_t i : inliers) {
    const Eigen::Vector3d d = points.row(i).transpose().cast<double>() - mean;
    cov += d * d.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(cov);
  Eigen::Vector3d normal = solver.eigenvectors().col(0);
  if (normal.z() < 0) normal = -normal;
  Plane plane;
  plane.normal = normal.cast<float>();
  plane.offset = static_cast<float>(-normal.dot(mean));
  return plane;
}

}  // namespace

Indices above_height(const Points& points, float z_threshold) {
  return select_where(points, [z_threshold](const Eigen::Vector3f& p) { return p.z() > z_threshold; });
}

Plane fit_ground_plane(const Points& points, const RansacOptions& options) {
  if (options.iterations <= 0) throw core::ConfigError("ransac.iterations", "must be positive");
  if (!(options.inlier_distance > 0)) throw core::ConfigError("ransac.inlier_distance", "must be positive");
  const Indices candidates = select_where(
      points, [&options](const Eigen::Vector3f& p) { return p.z() <= options.candidate_max_z; });
  if (candidates.size() < 3) {
    throw core::Error("ground plane fit: fewer than 3 points below z = " +
                      std::to_string(options.candidate_max_z));
  }
  const float min_normal_z = std::cos(options.max_tilt_degrees * static_cast<float>(M_PI) / 180.f);
  std::mt19937_64 rng(options.seed);
  std::uniform_int_distribution<std::size_t> pick(0, candidates.size() - 1);

  // The hypotheses are drawn in order from the seed, scored in parallel (the inlier counts are the time), and the
  // first with the most inliers wins: the same plane on any number of threads.
  const auto iterations = static_cast<std::size_t>(options.iterations);
  std::vector<Plane> planes(iterations);
  std::vector<std::uint8_t> usable(iterations, 0);
  for (std::size_t it = 0; it < iterations; ++it) {
    const Eigen::Vector3f a = points.row(candidates[pick(rng)]).transpose();
    const Eigen::Vector3f b = points.row(candidates[pick(rng)]).transpose();
    const Eigen::Vector3f c = points.row(candidates[pick(rng)]).transpose();
    Eigen::Vector3f normal = (b - a).cross(c - a);
    const float norm = normal.norm();
    if (!(norm > 1e-6f)) continue;  // degenerate sample
    normal /= norm;
    if (normal.z() < 0) normal = -normal;
    if (normal.z() < min_normal_z) continue;
    planes[it] = Plane{normal, -normal.dot(a)};
    usable[it] = 1;
  }
  std::vector<std::size_t> counts(iterations, 0);
  const auto n_iterations = static_cast<std::int64_t>(iterations);
#pragma omp parallel for schedule(static) if (candidates.size() * iterations > 100000)
  for (std::int64_t it = 0; it < n_iterations; ++it) {
    const auto k = static_cast<std::size_t>(it);
    if (!usable[k]) continue;
    std::size_t count = 0;
    for (std::int64_t i : candidates) {
      if (std::abs(planes[k].distance(points.row(i).transpose())) <= options.inlier_distance) ++count;
    }
    counts[k] = count;
  }
  std::size_t best_count = 0;
  Plane best;
  for (std::size_t it = 0; it < iterations; ++it) {
    if (usable[it] && counts[it] > best_count) {
      best_count = counts[it];
      best = planes[it];
    }
  }
  if (best_count < 3) throw core::Error("ground plane fit: no plane within the tilt limit was found");

  Indices inliers;
  for (std::int64_t i : candidates) {
    if (std::abs(best.distance(points.row(i).transpose())) <= options.inlier_distance) inliers.push_back(i);
  }
  const Plane refined = refit_plane(points, inliers);
  return refined.normal.z() >= min_normal_z ? refined : best;
}

Indices off_plane(const Points& points, const Plane& plane, float inlier_distance) {
  return select_where(points, [&](const Eigen::Vector3f& p) { return std::abs(plane.distance(p)) > inlier_distance; });
}

Indices within_range(const Points& points, float min_range, float max_range) {
  return select_where(points, [min_range, max_range](const Eigen::Vector3f& p) {
    const float r = std::hypot(p.x(), p.y());
    return r >= min_range && r <= max_range;
  });
}

Indices within_box(const Points& points, const Eigen::Vector3f& lower, const Eigen::Vector3f& upper) {
  return select_where(points, [&](const Eigen::Vector3f& p) {
    return (p.array() >= lower.array()).all() && (p.array() <= upper.array()).all();
  });
}

Indices within_azimuth(const Points& points, double fov_deg) {
  if (!(fov_deg > 0.0)) throw core::Error("azimuth crop: the field of view must be positive, got " + std::to_string(fov_deg));
  if (fov_deg >= 360.0) {
    Indices all(static_cast<std::size_t>(points.rows()));
    std::iota(all.begin(), all.end(), 0);
    return all;
  }
  const double limit = fov_deg / 2.0 * 3.14159265358979323846 / 180.0;
  return select_where(points, [limit](const Eigen::Vector3f& p) {
    return std::abs(std::atan2(static_cast<double>(p.y()), static_cast<double>(p.x()))) <= limit;
  });
}

Indices random_subsample(std::int64_t size, std::int64_t n, std::mt19937_64& rng) {
  if (n < 0) throw core::Error("random subsample: negative sample count " + std::to_string(n));
  if (n == 0) return {};
  if (size <= 0) throw core::Error("random subsample: cannot sample " + std::to_string(n) + " points from an empty cloud");
  Indices all(static_cast<std::size_t>(size));
  std::iota(all.begin(), all.end(), 0);
  if (n <= size) {
    // Partial Fisher-Yates: the first n entries are a uniform sample in random order.
    for (std::int64_t i = 0; i < n; ++i) {
      std::uniform_int_distribution<std::int64_t> pick(i, size - 1);
      std::swap(all[static_cast<std::size_t>(i)], all[static_cast<std::size_t>(pick(rng))]);
    }
    all.resize(static_cast<std::size_t>(n));
    return all;
  }
  std::shuffle(all.begin(), all.end(), rng);
  std::uniform_int_distribution<std::int64_t> pick(0, size - 1);
  for (std::int64_t i = size; i < n; ++i) all.push_back(pick(rng));
  return all;
}

Indices farthest_point_subsample(const Points& points, std::int64_t n, std::int64_t start) {
  const std::int64_t size = points.rows();
  if (n < 0) throw core::Error("farthest point subsample: negative sample count " + std::to_string(n));
  if (n == 0) return {};
  if (size == 0) throw core::Error("farthest point subsample: cannot sample " + std::to_string(n) + " points from an empty cloud");
  if (start < 0 || start >= size) throw core::Error("farthest point subsample: start index out of range");
  const std::int64_t distinct = std::min(n, size);
  Indices order;
  order.reserve(static_cast<std::size_t>(n));
  std::vector<float> min_dist2(static_cast<std::size_t>(size), std::numeric_limits<float>::infinity());
  std::int64_t current = start;
  for (std::int64_t k = 0; k < distinct; ++k) {
    order.push_back(current);
    const Eigen::Vector3f c = points.row(current).transpose();
    std::int64_t next = 0;
    float best = -1.f;
    for (std::int64_t i = 0; i < size; ++i) {
      const float d = (points.row(i).transpose() - c).squaredNorm();
      float& m = min_dist2[static_cast<std::size_t>(i)];
      if (d < m) m = d;
      if (m > best) {  // strict: ties keep the lowest index
        best = m;
        next = i;
      }
    }
    current = next;
  }
  for (std::int64_t k = distinct; k < n; ++k) order.push_back(order[static_cast<std::size_t>(k % distinct)]);
  return order;
}

Indices nearest_indices(const Points& points, const Eigen::Vector3f& centre, std::int64_t n) {
  const std::int64_t size = points.rows();
  if (n <= 0) return {};
  if (size == 0) throw core::Error("nearest_indices: the cloud is empty");
  Indices out(static_cast<std::size_t>(n));
  if (n >= size) {
    for (std::int64_t i = 0; i < n; ++i) out[static_cast<std::size_t>(i)] = i % size;
    return out;
  }
  std::vector<float> d(static_cast<std::size_t>(size));
  for (std::int64_t i = 0; i < size; ++i) {
    d[static_cast<std::size_t>(i)] = (points.row(i).transpose() - centre).squaredNorm();
  }
  // The n-th smallest distance; the points below it, then those at it by lower index, are the n nearest.
  std::vector<float> sorted = d;
  std::nth_element(sorted.begin(), sorted.begin() + (n - 1), sorted.end());
  const float nth = sorted[static_cast<std::size_t>(n - 1)];
  out.clear();
  Indices at_nth;
  for (std::int64_t i = 0; i < size; ++i) {
    const float di = d[static_cast<std::size_t>(i)];
    if (di < nth) {
      out.push_back(i);
    } else if (di == nth) {
      at_nth.push_back(i);
    }
  }
  at_nth.resize(static_cast<std::size_t>(n) - out.size());
  out.insert(out.end(), at_nth.begin(), at_nth.end());
  std::sort(out.begin(), out.end());
  return out;
}

Eigen::Vector3f centroid(const Points& points) {
  if (points.rows() == 0) return Eigen::Vector3f::Zero();
  return (points.cast<double>().colwise().sum() / static_cast<double>(points.rows())).transpose().cast<float>();
}

void translate(Points& points, const Eigen::Vector3f& offset) { points.rowwise() += offset.transpose(); }

GroundRemoval parse_ground_removal(const std::string& text, const std::string& key) {
  if (text == "none") return GroundRemoval::kNone;
  if (text == "height") return GroundRemoval::kHeight;
  if (text == "ransac") return GroundRemoval::kRansac;
  // "map": the Argoverse 2 challenge's ground (the map raster's), which Argoverse 2 logs and exports carry as labels.
  if (text == "labels" || text == "map") return GroundRemoval::kLabels;
  throw core::ConfigError(key, "unknown ground removal '" + text + "' (expected none, height, ransac, labels or map)");
}

std::string to_string(GroundRemoval method) {
  switch (method) {
    case GroundRemoval::kNone: return "none";
    case GroundRemoval::kHeight: return "height";
    case GroundRemoval::kRansac: return "ransac";
    case GroundRemoval::kLabels: return "labels";
  }
  return "none";
}

Indices non_ground(const Points& points, const GroundRemovalOptions& options,
                   const std::vector<std::int32_t>* ground_labels) {
  switch (options.method) {
    case GroundRemoval::kNone: {
      Indices all(static_cast<std::size_t>(points.rows()));
      std::iota(all.begin(), all.end(), 0);
      return all;
    }
    case GroundRemoval::kHeight:
      return above_height(points, options.height_threshold);
    case GroundRemoval::kRansac:
      return off_plane(points, fit_ground_plane(points, options.ransac), options.ransac.inlier_distance);
    case GroundRemoval::kLabels: {
      if (ground_labels == nullptr) throw core::Error("ground removal by labels: the data has no 'ground' labels");
      if (static_cast<Eigen::Index>(ground_labels->size()) != points.rows()) {
        throw core::Error("ground removal by labels: " + std::to_string(ground_labels->size()) +
                          " labels for " + std::to_string(points.rows()) + " points");
      }
      Indices out;
      for (Eigen::Index i = 0; i < points.rows(); ++i) {
        if ((*ground_labels)[static_cast<std::size_t>(i)] == 0) out.push_back(i);
      }
      return out;
    }
  }
  return {};
}

const std::vector<std::int32_t>* ground_labels(const std::map<std::string, std::vector<std::int32_t>>& labels) {
  const auto it = labels.find("ground");
  return it == labels.end() ? nullptr : &it->second;
}

core::FramePair remove_ground(const core::FramePair& pair, const GroundRemovalOptions& options) {
  if (options.method == GroundRemoval::kNone) return pair;
  const Indices keep1 = non_ground(pair.pos1, options, ground_labels(pair.labels));
  const Indices keep2 = non_ground(pair.pos2, options, ground_labels(pair.labels2));
  return core::select_points(pair, keep1, keep2);
}

core::PointCloud remove_ground(const core::PointCloud& cloud, const GroundRemovalOptions& options) {
  if (options.method == GroundRemoval::kNone) return cloud;
  std::vector<std::int32_t> labels;
  const std::vector<std::int32_t>* ground = nullptr;
  if (const auto it = cloud.fields.find("ground"); it != cloud.fields.end()) {
    labels.assign(it->second.begin(), it->second.end());
    ground = &labels;
  }
  return core::select_points(cloud, non_ground(cloud.xyz, options, ground));
}

}  // namespace sceneflow::data
