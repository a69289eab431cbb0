#pragma once
/// Colours that show flow at a glance: hue from the horizontal direction of
/// motion (as in optical-flow colour wheels), saturation from its magnitude.

#include <array>
#include <cstdint>
#include <vector>

#include "sceneflow/core/point_cloud.hpp"

namespace sceneflow::viz {

using Rgb = std::array<std::uint8_t, 3>;

/// HSV (h in [0,360), s and v in [0,1]) to 8-bit RGB.
Rgb hsv_to_rgb(float hue_degrees, float saturation, float value);

/// One colour per flow vector: hue = atan2(dy, dx), saturation =
/// min(1, |d| / max_magnitude), full value; zero flow is white.
/// max_magnitude <= 0 uses the largest magnitude in `flow`.
std::vector<Rgb> flow_colours(const core::Points& flow, float max_magnitude = 0.f);

}  // namespace sceneflow::viz
