#include "sceneflow/data/features.hpp"

#include "sceneflow/core/error.hpp"

namespace sceneflow::data {

InputFeatures parse_input_features(const std::string& text, const std::string& key) {
  if (text == "none") return InputFeatures::kNone;
  if (text == "color") return InputFeatures::kColor;
  throw core::ConfigError(key, "unknown features '" + text + "' (expected none or color)");
}

std::string to_string(InputFeatures features) { return features == InputFeatures::kColor ? "color" : "none"; }

const core::Points& frame_colors(const core::FramePair& pair, int frame) {
  const std::optional<core::Points>& colors = frame == 1 ? pair.color1 : pair.color2;
  const core::Points& pos = frame == 1 ? pair.pos1 : pair.pos2;
  const std::string name = frame == 1 ? "color1" : "color2";
  if (!colors) throw core::Error("colour features asked for, but the pair has no " + name);
  if (colors->rows() != pos.rows()) {
    throw core::Error(name + " has " + std::to_string(colors->rows()) + " rows for " + std::to_string(pos.rows()) +
                      " points");
  }
  return *colors;
}

}  // namespace sceneflow::data
