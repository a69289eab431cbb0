#pragma once
/// What a procedural driving world may contain. Each scene draws its counts,
/// sizes and speeds uniformly from these ranges, from its own seed.

#include <nlohmann/json_fwd.hpp>
#include <string>

#include "sceneflow/sim/config_types.hpp"

namespace sceneflow::sim {

/// Defaults describe a residential/urban street like KITTI's; every key is
/// listed with its default in configs/sim/*.json. Units: metres, seconds,
/// radians (rates in rad/s), m/s.
struct WorldConfig {
  // Extent of the world around the ego start (x along the road).
  double extent_ahead_m = 150.0;
  double extent_behind_m = 100.0;
  double extent_side_m = 60.0;
  double ground_cell_m = 1.0;  ///< height-field resolution
  /// Street furniture, parked cars and agents are placed within
  /// [-populated_behind_m, populated_ahead_m] along the road, where the
  /// sensor sees them well; buildings line the whole extent.
  double populated_ahead_m = 80.0;
  double populated_behind_m = 40.0;

  // Terrain: z = grade*x + cross_slope*y + curvature*x^2/2 + bumps.
  Range grade = {-0.03, 0.03};
  Range cross_slope = {-0.01, 0.01};
  Range vertical_curvature = {-4e-5, 4e-5};  ///< 1/m (4e-5: a 25 km crest radius)
  double bump_amplitude_m = 0.04;            ///< peak of the summed bumps
  Range bump_wavelength_m = {4.0, 15.0};

  // Road cross-section (road along x, centred on y = 0, right-hand traffic).
  CountRange lanes_per_direction = {1, 2};
  double lane_width_m = 3.5;
  double parking_lane_width_m = 2.3;
  Range sidewalk_width_m = {2.0, 4.0};
  Range kerb_height_m = {0.10, 0.18};

  // Buildings and walls along both sides.
  Range building_setback_m = {0.0, 4.0};
  Range building_length_m = {8.0, 30.0};
  Range building_depth_m = {8.0, 20.0};
  Range building_height_m = {4.0, 20.0};
  double building_gap_probability = 0.2;
  double wall_probability = 0.6;  ///< a wall or fence in a gap between buildings

  // Static street furniture and parked cars.
  CountRange poles = {10, 24};
  CountRange trees = {15, 35};
  CountRange parked_cars = {12, 30};

  // Moving agents (some of them stopped).
  CountRange moving_cars = {4, 12};
  double van_fraction = 0.25;  ///< share of cars (parked or moving) that are vans
  CountRange cyclists = {0, 4};
  CountRange pedestrians = {2, 12};
  Range car_length_m = {3.5, 5.0};
  Range van_length_m = {4.5, 6.0};
  Range car_speed_mps = {0.0, 15.0};
  Range cyclist_speed_mps = {3.0, 7.0};
  Range pedestrian_speed_mps = {1.0, 2.0};
  /// Walking pedestrians swing their legs and arms (a non-rigid motion); off, every pedestrian is rigid.
  bool articulated_pedestrians = false;
  double agent_yaw_rate_max = 0.15;  ///< |yaw rate| drawn uniformly up to this
  double stopped_fraction = 0.2;     ///< share of agents standing still

  // The ego vehicle (sensor carrier), in the first rightward lane.
  Range ego_speed_mps = {0.0, 15.0};
  double ego_yaw_rate_max = 0.05;

  /// Agents are placed so that none collide over [0, duration_s].
  double duration_s = 1.0;

  /// Reads keys of `json` over the defaults; unknown keys and bad values throw
  /// core::ConfigError naming "<prefix><key>".
  static WorldConfig from_json(const nlohmann::json& json, const std::string& prefix = "world.");
  /// Overrides the keys present in `json`, then validates.
  void apply_json(const nlohmann::json& json, const std::string& prefix = "world.");
  nlohmann::json to_json() const;
  /// Throws core::ConfigError for negative counts, empty ranges, probabilities
  /// outside [0, 1], non-positive sizes.
  void validate(const std::string& prefix = "world.") const;
};

}  // namespace sceneflow::sim
