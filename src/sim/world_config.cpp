#include "sceneflow/sim/world_config.hpp"

#include <limits>
#include <nlohmann/json.hpp>

#include "json_fields.hpp"

namespace sceneflow::sim {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

// One list of (key, member) pairs drives reading, writing and nothing else
// can drift out of sync.
template <typename Visitor, typename Config>
void visit_fields(Config& c, Visitor&& v) {
  v("extent_ahead_m", c.extent_ahead_m);
  v("extent_behind_m", c.extent_behind_m);
  v("extent_side_m", c.extent_side_m);
  v("ground_cell_m", c.ground_cell_m);
  v("populated_ahead_m", c.populated_ahead_m);
  v("populated_behind_m", c.populated_behind_m);
  v("grade", c.grade);
  v("cross_slope", c.cross_slope);
  v("vertical_curvature", c.vertical_curvature);
  v("bump_amplitude_m", c.bump_amplitude_m);
  v("bump_wavelength_m", c.bump_wavelength_m);
  v("lanes_per_direction", c.lanes_per_direction);
  v("lane_width_m", c.lane_width_m);
  v("parking_lane_width_m", c.parking_lane_width_m);
  v("sidewalk_width_m", c.sidewalk_width_m);
  v("kerb_height_m", c.kerb_height_m);
  v("building_setback_m", c.building_setback_m);
  v("building_length_m", c.building_length_m);
  v("building_depth_m", c.building_depth_m);
  v("building_height_m", c.building_height_m);
  v("building_gap_probability", c.building_gap_probability);
  v("wall_probability", c.wall_probability);
  v("poles", c.poles);
  v("trees", c.trees);
  v("parked_cars", c.parked_cars);
  v("moving_cars", c.moving_cars);
  v("van_fraction", c.van_fraction);
  v("cyclists", c.cyclists);
  v("pedestrians", c.pedestrians);
  v("car_length_m", c.car_length_m);
  v("van_length_m", c.van_length_m);
  v("car_speed_mps", c.car_speed_mps);
  v("cyclist_speed_mps", c.cyclist_speed_mps);
  v("pedestrian_speed_mps", c.pedestrian_speed_mps);
  v("articulated_pedestrians", c.articulated_pedestrians);
  v("agent_yaw_rate_max", c.agent_yaw_rate_max);
  v("stopped_fraction", c.stopped_fraction);
  v("ego_speed_mps", c.ego_speed_mps);
  v("ego_yaw_rate_max", c.ego_yaw_rate_max);
  v("duration_s", c.duration_s);
}
}  // namespace

void WorldConfig::apply_json(const nlohmann::json& json, const std::string& prefix) {
  detail::JsonFields fields(json, prefix);
  visit_fields(*this, [&](const char* key, auto& member) { fields.read(key, member); });
  fields.finish();
  validate(prefix);
}

WorldConfig WorldConfig::from_json(const nlohmann::json& json, const std::string& prefix) {
  WorldConfig c;
  c.apply_json(json, prefix);
  return c;
}

nlohmann::json WorldConfig::to_json() const {
  nlohmann::json j = nlohmann::json::object();
  visit_fields(*this, [&](const char* key, const auto& member) {
    using T = std::decay_t<decltype(member)>;
    if constexpr (std::is_same_v<T, Range> || std::is_same_v<T, CountRange>) {
      j[key] = detail::to_json(member);
    } else {
      j[key] = member;
    }
  });
  return j;
}

void WorldConfig::validate(const std::string& p) const {
  using namespace detail;
  require_positive(p + "extent_ahead_m", extent_ahead_m);
  require_positive(p + "extent_behind_m", extent_behind_m);
  require_positive(p + "extent_side_m", extent_side_m);
  require_positive(p + "ground_cell_m", ground_cell_m);
  require_positive(p + "populated_ahead_m", populated_ahead_m);
  require_positive(p + "populated_behind_m", populated_behind_m);
  if (populated_ahead_m > extent_ahead_m) {
    throw core::ConfigError(p + "populated_ahead_m", "must not exceed extent_ahead_m");
  }
  if (populated_behind_m > extent_behind_m) {
    throw core::ConfigError(p + "populated_behind_m", "must not exceed extent_behind_m");
  }
  if ((extent_ahead_m + extent_behind_m) / ground_cell_m > 20000 || 2 * extent_side_m / ground_cell_m > 20000) {
    throw core::ConfigError(p + "ground_cell_m", "too fine for the extent (more than 20000 cells per axis)");
  }
  require_range(p + "grade", grade, -0.15, 0.15);
  require_range(p + "cross_slope", cross_slope, -0.1, 0.1);
  require_range(p + "vertical_curvature", vertical_curvature, -1e-3, 1e-3);
  require_non_negative(p + "bump_amplitude_m", bump_amplitude_m);
  require_range(p + "bump_wavelength_m", bump_wavelength_m, 1e-3, kInf);
  require_counts(p + "lanes_per_direction", lanes_per_direction);
  if (lanes_per_direction.lo < 1 || lanes_per_direction.hi > 6) {
    throw core::ConfigError(p + "lanes_per_direction", "must lie within [1, 6]");
  }
  require_positive(p + "lane_width_m", lane_width_m);
  require_non_negative(p + "parking_lane_width_m", parking_lane_width_m);
  require_range(p + "sidewalk_width_m", sidewalk_width_m, 0.5, kInf);
  require_range(p + "kerb_height_m", kerb_height_m, 0.0, 1.0);
  require_range(p + "building_setback_m", building_setback_m, 0.0, kInf);
  require_range(p + "building_length_m", building_length_m, 0.5, kInf);
  require_range(p + "building_depth_m", building_depth_m, 0.5, kInf);
  require_range(p + "building_height_m", building_height_m, 0.5, kInf);
  require_probability(p + "building_gap_probability", building_gap_probability);
  require_probability(p + "wall_probability", wall_probability);
  require_counts(p + "poles", poles);
  require_counts(p + "trees", trees);
  require_counts(p + "parked_cars", parked_cars);
  require_counts(p + "moving_cars", moving_cars);
  require_probability(p + "van_fraction", van_fraction);
  require_counts(p + "cyclists", cyclists);
  require_counts(p + "pedestrians", pedestrians);
  for (const auto* c : {&poles, &trees, &parked_cars, &moving_cars, &cyclists, &pedestrians}) {
    if (c->hi > 10000) throw core::ConfigError(p + "counts", "at most 10000 objects of one kind");
  }
  require_range(p + "car_length_m", car_length_m, 1.0, 20.0);
  require_range(p + "van_length_m", van_length_m, 1.0, 20.0);
  require_range(p + "car_speed_mps", car_speed_mps, 0.0, 100.0);
  require_range(p + "cyclist_speed_mps", cyclist_speed_mps, 0.0, 100.0);
  require_range(p + "pedestrian_speed_mps", pedestrian_speed_mps, 0.0, 100.0);
  require_non_negative(p + "agent_yaw_rate_max", agent_yaw_rate_max);
  require_probability(p + "stopped_fraction", stopped_fraction);
  require_range(p + "ego_speed_mps", ego_speed_mps, 0.0, 100.0);
  require_non_negative(p + "ego_yaw_rate_max", ego_yaw_rate_max);
  require_non_negative(p + "duration_s", duration_s);
}

}  // namespace sceneflow::sim
