#pragma once
/// The interactive viewer: one self-contained HTML file (three.js and the points embedded, nothing fetched when it
/// is opened) showing frame t (red), frame t+1 (green) and frame t moved by a flow (blue), flow colours, arrows,
/// ground truth against a prediction and per-point end-point error, with a timeline over several pairs.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "sceneflow/core/point_cloud.hpp"

namespace sceneflow::viz {

/// A named flow of frame t: a prediction ("prediction", "ours", "baseline", ...).
struct ViewerFlow {
  std::string name;
  core::Points flow;  ///< [N1,3]
};

/// One pair of the viewer's timeline.
struct ViewerFrame {
  std::string name;                          ///< shown on the timeline (a file stem, a sweep name)
  core::Points pos1;                         ///< [N1,3] frame t
  core::Points pos2;                         ///< [N2,3] frame t+1
  std::vector<ViewerFlow> predictions;       ///< each [N1,3]
  std::optional<core::Points> ground_truth;  ///< [N1,3]
};

struct ViewerOptions {
  std::string title = "sceneflow";
  /// Frame-t points drawn with a flow arrow (an even subsample); 0 = no arrows.
  std::int64_t arrow_count = 2000;
  /// The error colouring's scale: an end-point error of this many metres or more is drawn fully red.
  double error_scale_m = 0.3;
};

/// The code the page is made of: the page template and the viewer's module (viewer/ of the source tree) and
/// three.js's ES module with OrbitControls (npm's `three`, installed by scripts/setup.sh).
struct ViewerAssets {
  std::string page;            ///< viewer.html
  std::string app;             ///< viewer.js
  std::string three;           ///< three.module.min.js
  std::string orbit_controls;  ///< OrbitControls.js
  std::string source;          ///< the folder they were read from
};

/// The assets of the first folder of `folders` that holds all of them, either as laid out in the source tree
/// (viewer/viewer.html, node_modules/three/build/three.module.min.js, ...) or as installed
/// (viewer.html, three/three.module.min.js, ...). Throws core::Error, one line naming the folders searched,
/// when none does.
ViewerAssets find_viewer_assets(const std::vector<std::string>& folders);

/// Standard base64 (RFC 4648, with padding) of `size` bytes.
std::string base64_encode(const std::uint8_t* bytes, std::size_t size);

/// Points quantised to int16 for the page: value ≈ offset[c] + scale · q. The step (`scale`) is the largest
/// half-range over the three columns divided by 32767, so a cloud 200 m across keeps 3 mm.
struct QuantisedPoints {
  float offset[3] = {0.f, 0.f, 0.f};
  float scale = 1.f;
  std::vector<std::int16_t> values;  ///< [N*3], row-major
};

/// Quantises `points`; throws core::Error when a value is not finite.
QuantisedPoints quantise_points(const core::Points& points);

/// The page for `frames` (at least one). Throws core::Error for no frames, a flow whose row count is not the
/// frame's N1 (naming the frame and the flow) or a non-finite value.
std::string viewer_html(const std::vector<ViewerFrame>& frames, const ViewerOptions& options,
                        const ViewerAssets& assets);

/// viewer_html written to `path` (atomically); throws core::FileError when it cannot be written.
void write_viewer_html(const std::string& path, const std::vector<ViewerFrame>& frames, const ViewerOptions& options,
                       const ViewerAssets& assets);

}  // namespace sceneflow::viz
