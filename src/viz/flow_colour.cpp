#include "sceneflow/viz/flow_colour.hpp"

#include <algorithm>
#include <cmath>

namespace sceneflow::viz {

Rgb hsv_to_rgb(float hue_degrees, float saturation, float value) {
  const float h = std::fmod(std::fmod(hue_degrees, 360.f) + 360.f, 360.f) / 60.f;
  const float c = value * saturation;
  const float x = c * (1.f - std::abs(std::fmod(h, 2.f) - 1.f));
  const float m = value - c;
  float r = 0, g = 0, b = 0;
  switch (static_cast<int>(h)) {
    case 0: r = c, g = x; break;
    case 1: r = x, g = c; break;
    case 2: g = c, b = x; break;
    case 3: g = x, b = c; break;
    case 4: r = x, b = c; break;
    default: r = c, b = x; break;
  }
  auto byte = [m](float v) { return static_cast<std::uint8_t>(std::lround(std::clamp(v + m, 0.f, 1.f) * 255.f)); };
  return {byte(r), byte(g), byte(b)};
}

std::vector<Rgb> flow_colours(const core::Points& flow, float max_magnitude) {
  const Eigen::VectorXf magnitude = flow.rowwise().norm();
  if (max_magnitude <= 0.f) max_magnitude = flow.rows() > 0 ? magnitude.maxCoeff() : 1.f;
  if (!(max_magnitude > 0.f)) max_magnitude = 1.f;
  std::vector<Rgb> colours(static_cast<std::size_t>(flow.rows()));
  for (Eigen::Index i = 0; i < flow.rows(); ++i) {
    const float hue = std::atan2(flow(i, 1), flow(i, 0)) * 180.f / static_cast<float>(M_PI);
    colours[static_cast<std::size_t>(i)] = hsv_to_rgb(hue, std::min(1.f, magnitude(i) / max_magnitude), 1.f);
  }
  return colours;
}

}  // namespace sceneflow::viz
