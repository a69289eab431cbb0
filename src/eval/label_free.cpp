#include "sceneflow/eval/label_free.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>

#include "sceneflow/core/error.hpp"

namespace sceneflow::eval {

namespace {

void add_all(std::vector<DistanceSums>& to, const std::vector<DistanceSums>& from) {
  if (to.empty()) to.resize(from.size());
  if (from.empty()) return;
  if (to.size() != from.size()) throw core::Error("label-free measures: sums over different range bands");
  for (std::size_t k = 0; k < to.size(); ++k) {
    to[k].count += from[k].count;
    to[k].sum += from[k].sum;
  }
}

DistanceSums total(const std::vector<DistanceSums>& bands) {
  DistanceSums t;
  for (const DistanceSums& b : bands) {
    t.count += b.count;
    t.sum += b.sum;
  }
  return t;
}

nlohmann::json number_or_null(double v) { return std::isnan(v) ? nlohmann::json() : nlohmann::json(v); }

nlohmann::json bands_json(const std::vector<DistanceSums>& bands, const LabelFreeOptions& o) {
  nlohmann::json j = nlohmann::json::array();
  for (std::size_t k = 0; k < bands.size(); ++k) {
    nlohmann::json b = {{"from_m", o.range_edges[k]}, {"points", bands[k].count}, {"mean_m", number_or_null(bands[k].mean())}};
    if (k + 1 < o.range_edges.size()) b["to_m"] = o.range_edges[k + 1];
    j.push_back(b);
  }
  return j;
}

}  // namespace

double DistanceSums::mean() const {
  return count > 0 ? sum / static_cast<double>(count) : std::numeric_limits<double>::quiet_NaN();
}

void LabelFreeSums::add(const LabelFreeSums& other) {
  add_all(next_sweep, other.next_sweep);
  add_all(cycle, other.cycle);
  add_all(static_consistency, other.static_consistency);
}

DistanceSums LabelFreeSums::next_sweep_total() const { return total(next_sweep); }
DistanceSums LabelFreeSums::cycle_total() const { return total(cycle); }
DistanceSums LabelFreeSums::static_total() const { return total(static_consistency); }

nlohmann::json LabelFreeSums::to_json(const LabelFreeOptions& options) const {
  nlohmann::json j = {{"cap_m", options.cap},
                      {"next_sweep_m", number_or_null(next_sweep_total().mean())},
                      {"next_sweep_points", next_sweep_total().count},
                      {"next_sweep_by_range", bands_json(next_sweep, options)}};
  if (!cycle.empty()) {
    j["cycle_m"] = number_or_null(cycle_total().mean());
    j["cycle_by_range"] = bands_json(cycle, options);
  }
  if (!static_consistency.empty()) {
    j["static_consistency_m"] = number_or_null(static_total().mean());
    j["static_points"] = static_total().count;
    j["static_consistency_by_range"] = bands_json(static_consistency, options);
  }
  return j;
}

core::FramePair reversed_pair(const core::FramePair& pair) {
  core::FramePair r;
  r.pos1 = pair.pos2;
  r.pos2 = pair.pos1;
  r.color1 = pair.color2;
  r.color2 = pair.color1;
  r.labels = pair.labels2;
  r.labels2 = pair.labels;
  if (pair.ego_motion) r.ego_motion = pair.ego_motion->inverse();
  r.dt = pair.dt;
  return r;
}

LabelFreeSums label_free_sums(const core::Points& pos1, const core::Points& flow, const std::vector<std::uint8_t>& scored,
                              const registration::PointIndex& next, const core::Points* backward,
                              const registration::RigidMotion* odometry, const LabelFreeOptions& options) {
  const auto n = static_cast<std::size_t>(pos1.rows());
  if (flow.rows() != pos1.rows() || scored.size() != n) {
    throw core::Error("label-free measures: the flow or the mask does not cover frame 1");
  }
  if (backward != nullptr && backward->rows() != next.size()) {
    throw core::Error("label-free measures: the backward flow does not cover frame 2's indexed points");
  }
  const std::vector<float>& edges = options.range_edges;
  if (edges.empty() || edges.front() != 0.0f || !std::is_sorted(edges.begin(), edges.end())) {
    throw core::Error("label-free measures: range edges must start at 0 and increase");
  }
  LabelFreeSums s;
  s.next_sweep.resize(edges.size());
  if (backward != nullptr) s.cycle.resize(edges.size());
  if (odometry != nullptr) s.static_consistency.resize(edges.size());
  if (next.size() == 0) return s;
  const double cap = options.cap;
  for (std::size_t i = 0; i < n; ++i) {
    if (!scored[i]) continue;
    const auto r = static_cast<Eigen::Index>(i);
    const Eigen::RowVector3f moved = pos1.row(r) + flow.row(r);
    if (!moved.allFinite()) continue;
    const float range = std::hypot(pos1(r, 0), pos1(r, 1));
    const auto band = static_cast<std::size_t>(std::upper_bound(edges.begin(), edges.end(), range) - edges.begin()) - 1;
    const registration::PointIndex::Neighbour nn = next.nearest(moved.data());
    s.next_sweep[band].count += 1;
    s.next_sweep[band].sum += std::min(cap, std::sqrt(static_cast<double>(nn.dist2)));
    if (backward != nullptr) {
      const Eigen::RowVector3f back = moved + backward->row(nn.index);
      s.cycle[band].count += 1;
      s.cycle[band].sum += std::min(cap, static_cast<double>((back - pos1.row(r)).norm()));
    }
    if (odometry != nullptr) {
      const Eigen::RowVector3f still = (odometry->rotation * pos1.row(r).transpose() + odometry->translation).transpose();
      if (next.nearest(still.data()).dist2 > options.static_distance * options.static_distance) continue;
      s.static_consistency[band].count += 1;
      s.static_consistency[band].sum += std::min(cap, static_cast<double>((moved - still).norm()));
    }
  }
  return s;
}

}  // namespace sceneflow::eval
