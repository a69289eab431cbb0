#pragma once
/// Pictures of point clouds like the paper's figures: frame t, frame t+1 and
/// frame t moved by a flow, seen from above (bird's-eye) or in perspective.

#include <Eigen/Core>
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "sceneflow/core/point_cloud.hpp"
#include "sceneflow/viz/flow_colour.hpp"

namespace sceneflow::viz {

/// One set of points drawn in one colour (or one colour per point).
struct CloudLayer {
  std::string label;          ///< legend entry; empty for none
  core::Points points;        ///< [N,3], sensor frame (x forward, y left, z up)
  Rgb colour{0, 0, 0};
  std::vector<Rgb> colours;   ///< per-point colours; overrides `colour` when non-empty
  double point_radius = 1.2;  ///< pixels
};

enum class ViewKind {
  kBirdsEye,     ///< looking down: x forward is up in the image, y left is left
  kPerspective,  ///< a pinhole camera behind and above the sensor, looking forward
};

struct View {
  ViewKind kind = ViewKind::kBirdsEye;
  std::string title;
  /// Bird's-eye extent in metres (x_min, x_max, y_min, y_max); default: the
  /// layers' bounds, padded and made square in metres per pixel.
  std::optional<std::array<float, 4>> extent;
  Eigen::Vector3f eye{-10.f, 0.f, 7.f};     ///< perspective camera position (m)
  Eigen::Vector3f target{15.f, 0.f, 0.f};   ///< point the camera looks at (m)
  double field_of_view_degrees = 70.0;       ///< horizontal
};

struct Panel {
  View view;
  std::vector<CloudLayer> layers;  ///< drawn in order: later layers on top
};

/// Draws the panels on a grid of `columns` columns, each panel_width x
/// panel_height pixels, with titles, a legend per panel and a 5 m scale bar on
/// bird's-eye views, and writes a PNG. Throws core::Error for no panels and
/// core::FileError when the file cannot be written.
void write_render_png(const std::vector<Panel>& panels, const std::string& path, int columns = 2,
                      int panel_width = 800, int panel_height = 600);

/// The layers of the paper's figures: frame t in red, frame t+1 in green and
/// frame t moved by `flow` in blue (label "t + flow" or as given).
std::vector<CloudLayer> pair_layers(const core::Points& pos1, const core::Points& pos2, const core::Points& flow,
                                    const std::string& warped_label = "t + predicted flow",
                                    Rgb warped_colour = Rgb{0, 90, 255});

}  // namespace sceneflow::viz
