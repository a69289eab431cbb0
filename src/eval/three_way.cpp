#include "sceneflow/eval/three_way.hpp"

#include <cmath>

#include "sceneflow/eval/moving_points.hpp"
#include "sceneflow/sim/world.hpp"

namespace sceneflow::eval {

namespace {

bool is_movable_class(std::int32_t semantic) {
  using sim::SemanticClass;
  switch (static_cast<SemanticClass>(semantic)) {
    case SemanticClass::kCar:
    case SemanticClass::kVan:
    case SemanticClass::kCyclist:
    case SemanticClass::kPedestrian:
    case SemanticClass::kFlyingObject:
      return true;
    default:
      return false;
  }
}

nlohmann::json category_json(const metrics::FlowErrorSums& s) {
  nlohmann::json j = {{"points", s.count}};
  j["epe"] = s.count > 0 ? nlohmann::json(s.epe()) : nlohmann::json();
  return j;
}

}  // namespace

void ThreeWaySums::add(const ThreeWaySums& other) {
  foreground_dynamic.add(other.foreground_dynamic);
  foreground_static.add(other.foreground_static);
  background_static.add(other.background_static);
  background_dynamic.add(other.background_dynamic);
}

double ThreeWaySums::epe() const {
  double sum = 0;
  int categories = 0;
  for (const metrics::FlowErrorSums* s : {&foreground_dynamic, &foreground_static, &background_static}) {
    if (s->count == 0) continue;
    sum += s->epe();
    ++categories;
  }
  return categories > 0 ? sum / categories : std::nan("");
}

nlohmann::json ThreeWaySums::to_json() const {
  const double e = epe();
  nlohmann::json j;
  j["epe_3way"] = std::isnan(e) ? nlohmann::json() : nlohmann::json(e);
  j["foreground_dynamic"] = category_json(foreground_dynamic);
  j["foreground_static"] = category_json(foreground_static);
  j["background_static"] = category_json(background_static);
  j["background_dynamic"] = category_json(background_dynamic);
  return j;
}

void ThreeWayResult::add(const ThreeWayResult& other) {
  full.add(other.full);
  close.add(other.close);
}

nlohmann::json ThreeWayResult::to_json() const { return {{"full", full.to_json()}, {"close", close.to_json()}}; }

std::vector<std::uint8_t> foreground_points(const core::FramePair& pair) {
  const auto n = static_cast<std::size_t>(pair.pos1.rows());
  std::vector<std::uint8_t> out;
  if (const auto it = pair.labels.find("foreground"); it != pair.labels.end() && it->second.size() == n) {
    out.resize(n);
    for (std::size_t i = 0; i < n; ++i) out[i] = it->second[i] != 0 ? 1 : 0;
  } else if (const auto c = pair.labels.find("class"); c != pair.labels.end() && c->second.size() == n) {
    out.resize(n);
    for (std::size_t i = 0; i < n; ++i) out[i] = is_movable_class(c->second[i]) ? 1 : 0;
  }
  return out;
}

std::optional<ThreeWayResult> three_way_sums(const core::FramePair& pair, const core::Points& flow,
                                             const std::vector<std::uint8_t>& scored, const ThreeWayOptions& options) {
  const auto n = static_cast<std::size_t>(pair.pos1.rows());
  if (!pair.flow || flow.rows() != pair.pos1.rows() || scored.size() != n) return std::nullopt;
  const std::vector<std::uint8_t> foreground = foreground_points(pair);
  if (foreground.empty()) return std::nullopt;

  const std::optional<registration::RigidMotion> ego = scoring_ego_motion(pair, scored, options.fit_threshold);
  if (!ego) return std::nullopt;
  const core::Points ego_moved = static_positions(pair, *ego);
  const core::Points& truth = *pair.flow;
  const double dt = pair.dt && *pair.dt > 0 ? *pair.dt : options.default_dt;
  const double dynamic_distance = options.dynamic_speed * dt;

  // One mask per category and range; the metrics then come from the usual per-point sums.
  std::vector<std::uint8_t> masks[2][4];
  for (auto& range : masks) {
    for (auto& m : range) m.assign(n, 0);
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (!scored[i]) continue;
    const auto r = static_cast<Eigen::Index>(i);
    const float ax = std::abs(pair.pos1(r, 0)), ay = std::abs(pair.pos1(r, 1));
    if (ax > options.range || ay > options.range) continue;
    const Eigen::RowVector3f own = pair.pos1.row(r) + truth.row(r) - ego_moved.row(r);
    const bool dynamic = own.norm() >= dynamic_distance;
    const int category = foreground[i] ? (dynamic ? 0 : 1) : (dynamic ? 3 : 2);
    masks[0][category][i] = 1;
    if (ax <= options.close_range && ay <= options.close_range) masks[1][category][i] = 1;
  }
  ThreeWayResult out;
  ThreeWaySums* ranges[2] = {&out.full, &out.close};
  for (int k = 0; k < 2; ++k) {
    ranges[k]->foreground_dynamic = metrics::flow_error_sums(flow, truth, &masks[k][0]);
    ranges[k]->foreground_static = metrics::flow_error_sums(flow, truth, &masks[k][1]);
    ranges[k]->background_static = metrics::flow_error_sums(flow, truth, &masks[k][2]);
    ranges[k]->background_dynamic = metrics::flow_error_sums(flow, truth, &masks[k][3]);
  }
  return out;
}

}  // namespace sceneflow::eval
