#pragma once
/// The flying-objects domain, a stand-in for FlyingThings3D: random primitives
/// and composite shapes floating at random poses in front of a backdrop, each
/// with a large random rigid motion, seen by a pinhole depth camera (or
/// sampled on their surfaces). Its statistics are deliberately unlike driving:
/// no ground, objects everywhere in the frustum, large rotations.

#include <cstdint>
#include <nlohmann/json_fwd.hpp>
#include <string>

#include "sceneflow/core/point_cloud.hpp"
#include "sceneflow/sim/config_types.hpp"

namespace sceneflow::sim {

/// How points are drawn from a frame.
/// kDepth: random positions of the depth image (visible surfaces only);
/// kSurface: area-weighted points on every surface in view, hidden or not.
enum class FlyingSampling { kDepth, kSurface };

struct FlyingConfig {
  int points = 8192;                            ///< points per frame
  FlyingSampling sampling = FlyingSampling::kDepth;
  int image_width = 960;                        ///< FlyingThings3D's camera: 960 x 540, f = 1050 px
  int image_height = 540;
  double focal_px = 1050.0;
  double max_depth_m = 35.0;                    ///< farther points are dropped (FlowNet3D's preprocessing)
  CountRange objects = {6, 14};
  double composite_fraction = 0.4;              ///< share of objects built from 2-4 primitives
  Range object_size_m = {0.4, 3.0};
  Range object_depth_m = {3.0, 25.0};
  CountRange background_objects = {2, 4};       ///< large boxes behind the objects
  Range background_depth_m = {25.0, 34.0};      ///< the backdrop plane
  double max_rotation_deg = 10.0;               ///< per object, about a random axis
  double max_translation_m = 1.0;
  double camera_max_rotation_deg = 3.0;
  double camera_max_translation_m = 0.5;

  void apply_json(const nlohmann::json& json, const std::string& prefix = "flying.");
  static FlyingConfig from_json(const nlohmann::json& json, const std::string& prefix = "flying.");
  nlohmann::json to_json() const;
  void validate(const std::string& prefix = "flying.") const;
};

/// One labeled flying-objects pair in the project's frame convention
/// (camera at the origin of frame 1 looking along +x, y left, z up):
/// pos1/pos2 [<=points, 3], flow [N1,3], color1/color2 in 0..1,
/// labels "valid" (1: seen again at t+1, in view and not occluded),
/// "object_id", "class". Fewer than `points` points only when the view holds
/// fewer valid samples. Same (config, seed) -> identical pair.
core::FramePair generate_flying_pair(const FlyingConfig& config, std::uint64_t seed);

}  // namespace sceneflow::sim
