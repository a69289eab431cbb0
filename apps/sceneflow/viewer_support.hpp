#pragma once
// Shared by `view`, `infer --view` and `reproduce`: viewer frames from pairs, and where the viewer's code is.

#include <cstdint>
#include <string>
#include <vector>

#include "render_support.hpp"
#include "sceneflow/core/point_cloud.hpp"
#include "sceneflow/data/transforms.hpp"
#include "sceneflow/viz/viewer.hpp"

namespace sceneflow::cli {

/// Where the viewer's page and three.js are looked for, in order: $SCENEFLOW_VIEWER_DIR,
/// <prefix>/share/sceneflow/viewer next to the executable (an installed sceneflow), the source tree it was built from.
std::vector<std::string> viewer_asset_folders();

/// The viewer's code (viz::find_viewer_assets over viewer_asset_folders()); throws core::Error in one line.
viz::ViewerAssets viewer_assets();

/// One timeline entry: the pair with its ground truth (when labeled) and `predictions`, the ground points of both
/// frames (as `ground` finds them) left out, then at most `max_points` frame-t and frame-t+1 points kept (an even
/// subsample; 0 = all).
viz::ViewerFrame viewer_frame(const std::string& name, const core::FramePair& pair,
                              const std::vector<NamedFlow>& predictions, const data::GroundRemovalOptions& ground,
                              std::int64_t max_points = 0);

}  // namespace sceneflow::cli
