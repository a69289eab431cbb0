#include "sceneflow/registration/clusters.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "sceneflow/core/error.hpp"
#include "sceneflow/registration/point_index.hpp"

namespace sceneflow::registration {

std::vector<std::int32_t> euclidean_clusters(const core::Points& points, double radius, std::int64_t min_points) {
  const std::int64_t n = points.rows();
  std::vector<std::int32_t> component(static_cast<std::size_t>(n), -1);
  if (n == 0) return component;
  const PointIndex index(points);
  std::vector<std::vector<std::int64_t>> members;
  std::vector<std::int64_t> frontier, neighbours;
  for (std::int64_t seed = 0; seed < n; ++seed) {
    if (component[static_cast<std::size_t>(seed)] >= 0) continue;
    const auto id = static_cast<std::int32_t>(members.size());
    members.emplace_back();
    component[static_cast<std::size_t>(seed)] = id;
    frontier.assign(1, seed);
    while (!frontier.empty()) {
      const std::int64_t i = frontier.back();
      frontier.pop_back();
      members.back().push_back(i);
      const float query[3] = {points(i, 0), points(i, 1), points(i, 2)};
      index.within(query, static_cast<float>(radius), neighbours);
      for (std::int64_t j : neighbours) {
        if (component[static_cast<std::size_t>(j)] >= 0) continue;
        component[static_cast<std::size_t>(j)] = id;
        frontier.push_back(j);
      }
    }
  }
  // Components were found in order of their lowest point index; relabel by decreasing size.
  std::vector<std::int32_t> order(members.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](std::int32_t a, std::int32_t b) { return members[a].size() > members[b].size(); });
  std::vector<std::int32_t> labels(static_cast<std::size_t>(n), -1);
  std::int32_t next = 0;
  for (std::int32_t c : order) {
    if (static_cast<std::int64_t>(members[c].size()) < min_points) break;
    for (std::int64_t i : members[c]) labels[static_cast<std::size_t>(i)] = next;
    ++next;
  }
  return labels;
}

namespace {

// Mean distance from each moved point to its nearest frame-2 point, each capped at `cap`.
double capped_mean_distance(const core::Points& moved, const PointIndex& target, double cap) {
  if (moved.rows() == 0) return 0.0;
  double sum = 0.0;
  for (Eigen::Index i = 0; i < moved.rows(); ++i) {
    const float query[3] = {moved(i, 0), moved(i, 1), moved(i, 2)};
    const PointIndex::Neighbour nb = target.nearest(query);
    sum += nb.index < 0 ? cap : std::min(cap, static_cast<double>(std::sqrt(nb.dist2)));
  }
  return sum / static_cast<double>(moved.rows());
}

struct ClusterSummary {
  Eigen::Vector3f centroid;
  std::int64_t points;
};

std::vector<ClusterSummary> summarise_clusters(const core::Points& points, const ClusterRefinementOptions& o) {
  const std::vector<std::int32_t> labels =
      euclidean_clusters(points, o.cluster_radius, std::max<std::int64_t>(3, o.min_cluster_points));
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

}  // namespace

core::Points refine_flow_by_clusters(const core::Points& pos1, const core::Points& flow, const core::Points& pos2,
                                     const ClusterRefinementOptions& options, ClusterRefinementStats* stats,
                                     const RigidMotion* ego_motion) {
  if (pos1.rows() != flow.rows()) throw core::Error("cluster refinement: points and flow differ in size");
  ClusterRefinementStats local;
  core::Points refined = flow;
  if (pos1.rows() == 0 || pos2.rows() == 0) {
    if (stats) *stats = local;
    return refined;
  }
  const std::vector<std::int32_t> labels =
      euclidean_clusters(pos1, options.cluster_radius, std::max<std::int64_t>(3, options.min_cluster_points));
  const std::int32_t count = labels.empty() ? 0 : *std::max_element(labels.begin(), labels.end()) + 1;
  std::vector<std::vector<std::int64_t>> members(static_cast<std::size_t>(count));
  for (std::size_t i = 0; i < labels.size(); ++i) {
    if (labels[i] >= 0) members[static_cast<std::size_t>(labels[i])].push_back(static_cast<std::int64_t>(i));
  }
  const PointIndex target(pos2);
  const std::vector<ClusterSummary> clusters2 = options.max_hypotheses > 0 && options.search_radius > 0
                                                    ? summarise_clusters(pos2, options)
                                                    : std::vector<ClusterSummary>{};
  for (const auto& rows : members) {
    const core::Points source = core::select_rows(pos1, rows);
    const core::Points moved = source + core::select_rows(flow, rows);
    const RigidMotion fit = fit_rigid_motion(source, moved);
    RigidMotion icp = icp_rigid_motion(source, target, options.icp, fit);
    const double fit_score = capped_mean_distance(fit.apply(source), target, options.score_cap);
    double icp_score = capped_mean_distance(icp.apply(source), target, options.score_cap);
    bool from_hypothesis = false;
    const RigidMotion& base = ego_motion ? *ego_motion : fit;
    for (const Eigen::Vector3f& shift : hypotheses(base.apply(source), clusters2, options)) {
      RigidMotion start = base;
      start.translation += shift;
      const RigidMotion candidate = icp_rigid_motion(source, target, options.icp, start);
      const double score = capped_mean_distance(candidate.apply(source), target, options.score_cap);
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
      const double ego_score = capped_mean_distance(ego_motion->apply(source), target, options.score_cap);
      use_icp = icp_score < fit_score;
      if (std::min(fit_score, icp_score) > options.icp_ratio * ego_score) {
        chosen = ego_motion;
        use_icp = false;
      }
    } else {
      use_icp = icp_score <= options.icp_ratio * fit_score;
    }
    if (use_icp) chosen = &icp;
    const core::Points displaced = chosen->apply(source) - source;
    for (std::size_t k = 0; k < rows.size(); ++k) {
      refined.row(rows[k]) = displaced.row(static_cast<Eigen::Index>(k));
    }
    ++local.clusters;
    local.icp_chosen += use_icp ? 1 : 0;
    local.hypothesis_chosen += use_icp && from_hypothesis ? 1 : 0;
    local.ego_kept += chosen == ego_motion ? 1 : 0;
    local.points_refined += static_cast<std::int64_t>(rows.size());
  }
  if (stats) *stats = local;
  return refined;
}

}  // namespace sceneflow::registration
