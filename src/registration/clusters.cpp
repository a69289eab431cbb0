#include "sceneflow/registration/clusters.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <exception>
#include <functional>
#include <numeric>
#include <optional>
#include <tuple>
#include <unordered_map>

#include "sceneflow/core/error.hpp"
#include "sceneflow/core/voxel_key.hpp"
#include "sceneflow/registration/point_index.hpp"
#include "sceneflow/registration/subsample.hpp"

namespace sceneflow::registration {

namespace {

// A cubic cell of the clustering grid, as integer coordinates.
using CellKey = core::VoxelKey;
using CellKeyHash = core::VoxelHash;

}  // namespace

// Single linkage on a grid of cells of side radius/sqrt(3) (shrunk a little): any two points of one cell are
// within the radius, so a cell is linked as a whole, and two cells are linked when some pair of their points is.
// Only cells up to two apart can hold such a pair. The per-point radius search this replaces visited every
// neighbour of every point, which on a dense sweep (thousands of points within 1.25 m) took minutes.
std::vector<std::int32_t> euclidean_clusters(const core::Points& points, double radius, std::int64_t min_points) {
  const std::int64_t n = points.rows();
  std::vector<std::int32_t> labels(static_cast<std::size_t>(n), -1);
  if (n == 0) return labels;
  const double side = radius / std::sqrt(3.0) * (1.0 - 1e-4);
  const auto r2 = static_cast<float>(radius * radius);
  std::vector<CellKey> key(static_cast<std::size_t>(n));
  // Clamped so that absurd coordinates cannot overflow the integer cell (points 1e15 cells out share a cell).
  const auto cell = [&](std::int64_t i, int axis) {
    return static_cast<std::int64_t>(std::clamp(std::floor(points(i, axis) / side), -1e15, 1e15));
  };
  for (std::int64_t i = 0; i < n; ++i) key[static_cast<std::size_t>(i)] = {cell(i, 0), cell(i, 1), cell(i, 2)};
  // Points sorted by cell: cell c holds order[start[c] .. start[c + 1]).
  std::vector<std::int64_t> order(static_cast<std::size_t>(n));
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](std::int64_t a, std::int64_t b) {
    return key[static_cast<std::size_t>(a)] < key[static_cast<std::size_t>(b)];
  });
  std::vector<std::size_t> start;
  std::unordered_map<CellKey, std::size_t, CellKeyHash> cell_of;
  std::vector<std::size_t> point_cell(static_cast<std::size_t>(n));
  for (std::size_t k = 0; k < order.size(); ++k) {
    const CellKey& c = key[static_cast<std::size_t>(order[k])];
    if (k == 0 || !(c == key[static_cast<std::size_t>(order[k - 1])])) {
      cell_of.emplace(c, start.size());
      start.push_back(k);
    }
    point_cell[static_cast<std::size_t>(order[k])] = start.size() - 1;
  }
  const std::size_t cells = start.size();
  start.push_back(order.size());

  std::vector<std::size_t> parent(cells);
  std::iota(parent.begin(), parent.end(), 0);
  const auto find = [&](std::size_t i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  };
  const auto linked = [&](std::size_t a, std::size_t b) {
    for (std::size_t i = start[a]; i < start[a + 1]; ++i) {
      const auto p = points.row(order[i]);
      for (std::size_t j = start[b]; j < start[b + 1]; ++j) {
        const auto q = points.row(order[j]);
        const float dx = p(0) - q(0), dy = p(1) - q(1), dz = p(2) - q(2);
        if (dx * dx + dy * dy + dz * dz <= r2) return true;
      }
    }
    return false;
  };
  // Half of the offsets in [-2, 2]^3, nearest first, so that most far pairs are already joined when reached.
  std::vector<std::array<int, 3>> offsets;
  for (int dx = -2; dx <= 2; ++dx) {
    for (int dy = -2; dy <= 2; ++dy) {
      for (int dz = -2; dz <= 2; ++dz) {
        if (std::make_tuple(dx, dy, dz) > std::make_tuple(0, 0, 0)) offsets.push_back({dx, dy, dz});
      }
    }
  }
  const auto gap = [](const std::array<int, 3>& d) {
    int g = 0;
    for (int v : d) g += std::max(std::abs(v) - 1, 0);
    return g;
  };
  std::stable_sort(offsets.begin(), offsets.end(), [&](const auto& a, const auto& b) { return gap(a) < gap(b); });
  for (const auto& d : offsets) {
    for (std::size_t a = 0; a < cells; ++a) {
      const CellKey& c = key[static_cast<std::size_t>(order[start[a]])];
      const auto other = cell_of.find({c.x + d[0], c.y + d[1], c.z + d[2]});
      if (other == cell_of.end()) continue;
      const std::size_t ra = find(a), rb = find(other->second);
      if (ra != rb && linked(a, other->second)) parent[ra] = rb;
    }
  }

  // Components by decreasing size, ties by their lowest point index.
  std::vector<std::int64_t> size(cells, 0), lowest(cells, n);
  std::vector<std::size_t> root(static_cast<std::size_t>(n));
  for (std::int64_t i = 0; i < n; ++i) {
    const std::size_t r = find(point_cell[static_cast<std::size_t>(i)]);
    root[static_cast<std::size_t>(i)] = r;
    ++size[r];
    lowest[r] = std::min(lowest[r], i);
  }
  std::vector<std::size_t> roots;
  for (std::size_t c = 0; c < cells; ++c) {
    if (size[c] > 0) roots.push_back(c);
  }
  std::sort(roots.begin(), roots.end(), [&](std::size_t a, std::size_t b) {
    return size[a] != size[b] ? size[a] > size[b] : lowest[a] < lowest[b];
  });
  std::vector<std::int32_t> label_of(cells, -1);
  for (std::size_t k = 0; k < roots.size() && size[roots[k]] >= min_points; ++k) {
    label_of[roots[k]] = static_cast<std::int32_t>(k);
  }
  for (std::int64_t i = 0; i < n; ++i)
    labels[static_cast<std::size_t>(i)] = label_of[root[static_cast<std::size_t>(i)]];
  return labels;
}

namespace {

// Mean distance from each moved point to its nearest frame-2 point, each capped at `cap`.
double capped_mean_distance(const core::Points& moved, const PointIndex& target, double cap) {
  if (moved.rows() == 0) return 0.0;
  double sum = 0.0;
  // A point farther than the cap scores the cap: the search need not go beyond it (with a margin, so that a
  // distance just above it, which its float square root may round to the cap or below, is still found).
  const double bound2 = cap * cap * (1 + 1e-6);
  for (Eigen::Index i = 0; i < moved.rows(); ++i) {
    const float query[3] = {moved(i, 0), moved(i, 1), moved(i, 2)};
    const PointIndex::Neighbour nb = target.nearest(query, bound2);
    sum += nb.index < 0 ? cap : std::min(cap, static_cast<double>(std::sqrt(nb.dist2)));
  }
  return sum / static_cast<double>(moved.rows());
}

struct ClusterSummary {
  Eigen::Vector3f centroid;
  std::int64_t points;
};

std::vector<ClusterSummary> summarise_clusters(const core::Points& points, const std::vector<std::int32_t>& labels) {
  std::vector<ClusterSummary> out;
  for (std::size_t i = 0; i < labels.size(); ++i) {
    if (labels[i] < 0) continue;
    const auto c = static_cast<std::size_t>(labels[i]);
    if (out.size() <= c) out.resize(c + 1, {Eigen::Vector3f::Zero(), 0});
    out[c].centroid += points.row(static_cast<Eigen::Index>(i)).transpose();
    ++out[c].points;
  }
  for (auto& s : out) s.centroid /= static_cast<float>(s.points);
  return out;
}

// Translations from the centroid of `moved` (a cluster under its default motion) to the centroids of the
// frame-2 clusters of similar size within the search radius, nearest first, at most max_hypotheses.
std::vector<Eigen::Vector3f> hypotheses(const core::Points& moved, const std::vector<ClusterSummary>& clusters2,
                                        const ClusterRefinementOptions& o) {
  const Eigen::Vector3f centre = moved.colwise().mean().transpose();
  const auto n = static_cast<double>(moved.rows());
  std::vector<std::pair<float, Eigen::Vector3f>> near;
  for (const ClusterSummary& c : clusters2) {
    const Eigen::Vector3f shift = c.centroid - centre;
    const double ratio = static_cast<double>(c.points) / n;
    if (ratio < 0.5 || ratio > 2.0 || shift.norm() > o.search_radius) continue;
    near.emplace_back(shift.norm(), shift);
  }
  std::sort(near.begin(), near.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<Eigen::Vector3f> out;
  for (std::size_t i = 0; i < near.size() && static_cast<std::int64_t>(i) < o.max_hypotheses; ++i) {
    out.push_back(near[i].second);
  }
  return out;
}

// Whether the estimate calls a cluster still: it departs from the ego motion (`at_ego`, the cluster's points
// moved by it) by less than `min_motion` on average, and speaks for at least half of the cluster's points.
bool still_by_estimate(const std::vector<std::int64_t>& rows, const core::Points& moved, const core::Points& at_ego,
                       const std::vector<std::uint8_t>* informed, double min_motion) {
  if (min_motion <= 0) return false;
  if (informed) {
    std::size_t seen = 0;
    for (std::int64_t r : rows) seen += (*informed)[static_cast<std::size_t>(r)] ? 1 : 0;
    if (2 * seen < rows.size()) return false;
  }
  return (moved - at_ego).rowwise().norm().mean() < min_motion;
}

// Whether a cluster is too wide to be one moving thing: the diagonal of its horizontal bounding box exceeds
// `max_extent` (0: no limit).
bool still_by_extent(const core::Points& source, double max_extent) {
  if (max_extent <= 0) return false;
  const Eigen::Vector2f lo = source.leftCols<2>().colwise().minCoeff();
  const Eigen::Vector2f hi = source.leftCols<2>().colwise().maxCoeff();
  return (hi - lo).norm() > max_extent;
}

// How firmly the surfaces of a cluster pin down a displacement along the unit `direction`: the mean of (n·d)²
// over its points with a surface normal n. About 1/3 for normals spread evenly, 0 for a plane containing the
// direction. Unknown (nullopt) where fewer than a quarter of the points have a normal: the scan rings of a
// sparse sensor are lines, not surfaces, at the scale of a few neighbours, and say nothing either way.
std::optional<double> constraint_along(const core::Points& source, const Eigen::Vector3d& direction, int neighbours) {
  const PointIndex index(source);
  std::vector<std::int64_t> scratch;
  Eigen::Vector3d normal;
  double sum = 0.0;
  std::int64_t count = 0;
  for (Eigen::Index i = 0; i < source.rows(); ++i) {
    if (!fit_surface_normal(index, i, neighbours, scratch, normal)) continue;
    const double c = normal.dot(direction);
    sum += c * c;
    ++count;
  }
  if (4 * count < source.rows()) return std::nullopt;
  return sum / static_cast<double>(count);
}

}  // namespace

// The non-rigid step: each point of `placed` (the cluster `source` moved rigidly) moved further by the mean,
// over the cluster's points within nonrigid_smoothing of it in frame 1, of their offsets to frame 2's nearest
// point (those within nonrigid_distance; the others pull by nothing).
void pull_towards(core::Points& placed, const core::Points& source, const PointIndex& target,
                  const ClusterRefinementOptions& o) {
  const Eigen::Index n = placed.rows();
  core::Points pull = core::Points::Zero(n, 3);
  const double d2 = o.nonrigid_distance * o.nonrigid_distance;
  for (Eigen::Index i = 0; i < n; ++i) {
    const auto hit = target.nearest(placed.row(i).data());
    if (hit.index >= 0 && hit.dist2 <= d2) pull.row(i) = target.points().row(hit.index) - placed.row(i);
  }
  const PointIndex around(source);
  std::vector<std::int64_t> near;
  for (Eigen::Index i = 0; i < n; ++i) {
    around.within(source.row(i).data(), static_cast<float>(o.nonrigid_smoothing), near);
    Eigen::RowVector3f sum = Eigen::RowVector3f::Zero();
    for (std::int64_t j : near) sum += pull.row(static_cast<Eigen::Index>(j));
    if (!near.empty()) placed.row(i) += sum / static_cast<float>(near.size());
  }
}

ClusterRefinementStats& ClusterRefinementStats::operator+=(const ClusterRefinementStats& o) {
  clusters += o.clusters;
  icp_chosen += o.icp_chosen;
  ego_kept += o.ego_kept;
  still_by_estimate += o.still_by_estimate;
  still_by_extent += o.still_by_extent;
  still_by_score += o.still_by_score;
  unconstrained += o.unconstrained;
  hypothesis_chosen += o.hypothesis_chosen;
  points_refined += o.points_refined;
  split += o.split;
  nonrigid += o.nonrigid;
  return *this;
}

FrameClusters cluster_frame(const core::Points& points, const ClusterRefinementOptions& options) {
  FrameClusters out;
  out.radius = options.cluster_radius;
  out.min_points = std::max<std::int64_t>(3, options.min_cluster_points);
  out.labels = euclidean_clusters(points, out.radius, out.min_points);
  return out;
}

namespace {

void check_frame(const FrameClusters* given, const core::Points& points, const ClusterRefinementOptions& options,
                 const char* frame) {
  if (given == nullptr) return;
  if (given->labels.size() != static_cast<std::size_t>(points.rows()) || given->radius != options.cluster_radius ||
      given->min_points != std::max<std::int64_t>(3, options.min_cluster_points)) {
    throw core::Error(std::string("cluster refinement: the given clusters of ") + frame +
                      " are not of its points at this linkage");
  }
}

// What refine_flow_by_clusters and explained_by_motion start from: frame 1's rows by cluster and frame 2's
// kd-tree, each taken from `given` where it is there (checked to be of these frames) or made here.
struct Frames {
  std::vector<std::vector<std::int64_t>> members;  // frame-1 rows of cluster 0, 1, ... (largest first)
  std::optional<PointIndex> own_index;
  const PointIndex* given_index = nullptr;
  const PointIndex& target() const { return given_index ? *given_index : *own_index; }
};

void check_index(const ClusterFrames& given, const core::Points& pos2) {
  if (given.index2 && given.index2->size() != pos2.rows()) {
    throw core::Error("cluster refinement: the given frame-2 index is not of frame 2's points");
  }
}

// Only for non-empty frames (after the checks above).
Frames frames_of(const core::Points& pos1, const core::Points& pos2, const ClusterRefinementOptions& options,
                 const ClusterFrames& given) {
  Frames f;
  const FrameClusters own1 = given.clusters1 ? FrameClusters{} : cluster_frame(pos1, options);
  const std::vector<std::int32_t>& labels = given.clusters1 ? given.clusters1->labels : own1.labels;
  const std::int32_t count = labels.empty() ? 0 : *std::max_element(labels.begin(), labels.end()) + 1;
  f.members.resize(static_cast<std::size_t>(count));
  for (std::size_t i = 0; i < labels.size(); ++i) {
    if (labels[i] >= 0) f.members[static_cast<std::size_t>(labels[i])].push_back(static_cast<std::int64_t>(i));
  }
  f.given_index = given.index2;
  if (!given.index2) f.own_index.emplace(pos2);
  return f;
}

}  // namespace

core::Points refine_flow_by_clusters(const core::Points& pos1, const core::Points& flow, const core::Points& pos2,
                                     const ClusterRefinementOptions& options, ClusterRefinementStats* stats,
                                     const RigidMotion* ego_motion, const std::vector<std::uint8_t>* informed,
                                     const ClusterFrames* frames) {
  if (pos1.rows() != flow.rows()) throw core::Error("cluster refinement: points and flow differ in size");
  if (informed && informed->size() != static_cast<std::size_t>(pos1.rows())) {
    throw core::Error("cluster refinement: points and their informed mask differ in size");
  }
  const ClusterFrames given = frames ? *frames : ClusterFrames{};
  check_frame(given.clusters1, pos1, options, "frame 1");
  check_frame(given.clusters2, pos2, options, "frame 2");
  check_index(given, pos2);
  ClusterRefinementStats local;
  core::Points refined = flow;
  if (pos1.rows() == 0 || pos2.rows() == 0) {
    if (stats) *stats = local;
    return refined;
  }
  const Frames prepared = frames_of(pos1, pos2, options, given);
  const std::vector<std::vector<std::int64_t>>& members = prepared.members;
  const PointIndex& target = prepared.target();
  std::vector<ClusterSummary> clusters2;
  if (options.max_hypotheses > 0 && options.search_radius > 0) {
    clusters2 = summarise_clusters(pos2, given.clusters2 ? given.clusters2->labels : cluster_frame(pos2, options).labels);
  }
  // Every point of a cluster gets the cluster's motion (`placed`: the cluster's points moved by it).
  const auto assign = [&](const std::vector<std::int64_t>& rows, const core::Points& source,
                          const core::Points& placed, ClusterRefinementStats& local) {
    const core::Points displaced = placed - source;
    for (std::size_t k = 0; k < rows.size(); ++k) refined.row(rows[k]) = displaced.row(static_cast<Eigen::Index>(k));
    ++local.clusters;
    local.points_refined += static_cast<std::int64_t>(rows.size());
  };
  // One cluster's motion (`rows` of pos1), then, where it leaves a part of the cluster unexplained, its parts'.
  // Clusters touch disjoint rows of `refined`, so they are refined in parallel, each counting into its own stats.
  const std::function<void(const std::vector<std::int64_t>&, double, int, ClusterRefinementStats&)> refine_cluster =
      [&](const std::vector<std::int64_t>& rows, double radius, int depth, ClusterRefinementStats& local) {
    const core::Points source = core::select_rows(pos1, rows);
    const core::Points moved = source + core::select_rows(flow, rows);
    const core::Points at_ego = ego_motion ? ego_motion->apply(source) : core::Points();
    // Clusters the estimate calls still, or too wide to be one moving thing, keep the ego motion unsearched.
    const bool by_estimate =
        ego_motion && still_by_estimate(rows, moved, at_ego, informed, options.min_estimated_motion);
    const bool by_extent = ego_motion && !by_estimate && still_by_extent(source, options.max_extent);
    if (by_estimate || by_extent) {
      assign(rows, source, at_ego, local);
      ++local.ego_kept;
      local.still_by_estimate += by_estimate ? 1 : 0;
      local.still_by_extent += by_extent ? 1 : 0;
      return;
    }
    // Registered and scored on a random subset of a large cluster: a wall's thousands of points pin its motion no
    // better than a thousand of them do.
    const core::Points sample = subsample(source, options.max_registered_points);
    const double ego_score =
        ego_motion ? capped_mean_distance(ego_motion->apply(sample), target, options.score_cap) : 0.0;
    if (ego_motion && options.static_score > 0 && ego_score <= options.static_score) {
      assign(rows, source, at_ego, local);
      ++local.ego_kept;
      ++local.still_by_score;
      return;
    }
    const RigidMotion fit = fit_rigid_motion(source, moved);
    RigidMotion icp = icp_rigid_motion(sample, target, options.icp, fit);
    const double fit_score = capped_mean_distance(fit.apply(sample), target, options.score_cap);
    double icp_score = capped_mean_distance(icp.apply(sample), target, options.score_cap);
    bool from_hypothesis = false;
    const core::Points base_placed = ego_motion ? at_ego : fit.apply(source);
    const RigidMotion& base = ego_motion ? *ego_motion : fit;
    for (const Eigen::Vector3f& shift : hypotheses(base_placed, clusters2, options)) {
      RigidMotion start = base;
      start.translation += shift;
      const RigidMotion candidate = icp_rigid_motion(sample, target, options.icp, start);
      const double score = capped_mean_distance(candidate.apply(sample), target, options.score_cap);
      if (score < icp_score) {
        icp = candidate;
        icp_score = score;
        from_hypothesis = true;
      }
    }
    // On static structure the sampling of a sweep moves with the sensor, so ICP (or a noisy estimate) can
    // slide a cluster a little and still lower its distance to frame 2: only a large gain over the default
    // (the ego motion where known, else the fit) counts as explaining the cluster better.
    const RigidMotion* chosen = &fit;
    bool use_icp = false;
    if (ego_motion) {
      use_icp = icp_score < fit_score;
      if (std::min(fit_score, icp_score) > options.icp_ratio * ego_score) {
        chosen = ego_motion;
        use_icp = false;
      }
    } else {
      use_icp = icp_score <= options.icp_ratio * fit_score;
    }
    if (use_icp) chosen = &icp;
    core::Points placed = chosen == ego_motion ? at_ego : chosen->apply(source);
    if (ego_motion && chosen != ego_motion && options.min_constraint > 0) {
      const Eigen::Vector3d departure = (placed - at_ego).colwise().mean().transpose().cast<double>();
      const std::optional<double> constraint =
          departure.norm() > 1e-6 ? constraint_along(source, departure.normalized(), options.icp.normal_neighbours)
                                  : std::nullopt;
      if (constraint && *constraint < options.min_constraint) {
        chosen = ego_motion;
        use_icp = false;
        placed = at_ego;
        ++local.unconstrained;
      }
    }
    // Touching objects: where this motion leaves a part of the cluster far from frame 2, the cluster is
    // clustered again at half the distance and the parts are refined on their own; the parts' motions are kept
    // where they depart from this one (by split_gain on average), else the cluster keeps its one motion.
    if (depth < options.split_depth && static_cast<std::int64_t>(rows.size()) >= 2 * options.min_cluster_points) {
      const double d2 = options.split_distance * options.split_distance;
      std::size_t unexplained = 0;
      for (Eigen::Index i = 0; i < placed.rows(); ++i) unexplained += target.nearest(placed.row(i).data()).dist2 > d2 ? 1 : 0;
      const double share = static_cast<double>(unexplained) / static_cast<double>(rows.size());
      const std::vector<std::int32_t> parts =
          share >= options.split_fraction
              ? euclidean_clusters(source, 0.5 * radius, std::max<std::int64_t>(3, options.min_cluster_points))
              : std::vector<std::int32_t>{};
      const std::int32_t n_parts = parts.empty() ? 0 : *std::max_element(parts.begin(), parts.end()) + 1;
      if (n_parts > 1) {
        const ClusterRefinementStats before = local;
        const core::Points whole = placed - source;
        std::vector<std::vector<std::int64_t>> part_rows(static_cast<std::size_t>(n_parts));
        for (std::size_t k = 0; k < parts.size(); ++k) {
          if (parts[k] >= 0) {
            part_rows[static_cast<std::size_t>(parts[k])].push_back(rows[k]);
          } else {
            refined.row(rows[k]) = whole.row(static_cast<Eigen::Index>(k));  // in no part: the cluster's motion
          }
        }
        for (const auto& part : part_rows) refine_cluster(part, 0.5 * radius, depth + 1, local);
        double departure = 0;
        for (std::size_t k = 0; k < rows.size(); ++k) {
          departure += (refined.row(rows[k]) - whole.row(static_cast<Eigen::Index>(k))).norm();
        }
        if (departure / static_cast<double>(rows.size()) > options.split_gain) {
          ++local.split;
          return;
        }
        local = before;  // the parts move as the whole does: one motion it is
      }
    }
    if (chosen != ego_motion && options.nonrigid_extent > 0 && !still_by_extent(source, options.nonrigid_extent)) {
      pull_towards(placed, source, target, options);
      ++local.nonrigid;
    }
    assign(rows, source, placed, local);
    local.icp_chosen += use_icp ? 1 : 0;
    local.hypothesis_chosen += use_icp && from_hypothesis ? 1 : 0;
    local.ego_kept += chosen == ego_motion ? 1 : 0;
  };
  // Largest first (the clustering's order), handed out one at a time: a wall's cluster costs as much as dozens of
  // cars'.
  std::vector<ClusterRefinementStats> per_cluster(members.size());
  const auto clusters = static_cast<std::int64_t>(members.size());
  std::exception_ptr failure;  // an exception must not leave a parallel region
#pragma omp parallel for schedule(dynamic, 1)
  for (std::int64_t c = 0; c < clusters; ++c) {
    const auto k = static_cast<std::size_t>(c);
    try {
      refine_cluster(members[k], options.cluster_radius, 0, per_cluster[k]);
    } catch (...) {
#pragma omp critical(sceneflow_cluster_failure)
      if (!failure) failure = std::current_exception();
    }
  }
  if (failure) std::rethrow_exception(failure);
  for (const ClusterRefinementStats& s : per_cluster) local += s;
  if (stats) *stats = local;
  return refined;
}

std::vector<std::uint8_t> explained_by_motion(const core::Points& pos1, const core::Points& pos2,
                                              const RigidMotion& ego_motion, const ClusterRefinementOptions& options,
                                              const ClusterFrames* frames) {
  if (!(options.static_score > 0)) {
    throw core::ConfigError("cluster_static_score", "must be positive for clusters to count as explained by the ego motion");
  }
  const ClusterFrames given = frames ? *frames : ClusterFrames{};
  check_frame(given.clusters1, pos1, options, "frame 1");
  check_index(given, pos2);
  std::vector<std::uint8_t> explained(static_cast<std::size_t>(pos1.rows()), 0);
  if (pos1.rows() == 0 || pos2.rows() == 0) return explained;
  const Frames prepared = frames_of(pos1, pos2, options, given);
  const std::vector<std::vector<std::int64_t>>& members = prepared.members;
  const PointIndex& target = prepared.target();
  // The tests of refine_cluster that come before any use of the flow, on the same subset.
  const auto clusters = static_cast<std::int64_t>(members.size());
#pragma omp parallel for schedule(dynamic, 4)
  for (std::int64_t c = 0; c < clusters; ++c) {
    const std::vector<std::int64_t>& rows = members[static_cast<std::size_t>(c)];
    const core::Points source = core::select_rows(pos1, rows);
    const bool wide = still_by_extent(source, options.max_extent);
    const bool still =
        wide || capped_mean_distance(ego_motion.apply(subsample(source, options.max_registered_points)), target,
                                     options.score_cap) <= options.static_score;
    if (still) {
      for (std::int64_t r : rows) explained[static_cast<std::size_t>(r)] = 1;
    }
  }
  return explained;
}

}  // namespace sceneflow::registration
