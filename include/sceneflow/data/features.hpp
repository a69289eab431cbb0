#pragma once
/// The per-point features the network gets beside the positions (FlowNet3D's f_i: colour, intensity, ...).

#include <string>

#include "sceneflow/core/point_cloud.hpp"

namespace sceneflow::data {

enum class InputFeatures {
  /// Zeros: LiDAR sweeps, and every model meant to move between domains (the original fed zeros on KITTI).
  kNone,
  /// The pair's colours (color1/color2, 0..1), as FlowNet3D is trained on FlyingThings3D: geometry alone does
  /// not say how a flat textured surface slides along itself.
  kColor,
};
InputFeatures parse_input_features(const std::string& text, const std::string& key);
std::string to_string(InputFeatures features);

/// The colours of frame 1 (frame = 1) or frame 2 of `pair`. Throws core::Error when the pair has none or their
/// row count differs from the frame's.
const core::Points& frame_colors(const core::FramePair& pair, int frame);

}  // namespace sceneflow::data
