#pragma once
// Shared by `render` and `infer --render`.

#include <string>
#include <vector>

#include "sceneflow/core/point_cloud.hpp"
#include "sceneflow/data/transforms.hpp"
#include "sceneflow/viz/render.hpp"

namespace sceneflow::cli {

struct NamedFlow {
  std::string name;
  core::Points flow;  ///< [N1,3]
};

/// Bird's-eye and perspective panels per flow, then a flow-coloured view of the first.
void render_pair_views(const core::FramePair& pair, const std::vector<NamedFlow>& flows, const std::string& path);

/// As render_pair_views, with the ground points of both frames (as `ground` finds them) left out: from above
/// they hide the objects.
void render_pair_views_without_ground(const core::FramePair& pair, std::vector<NamedFlow> flows,
                                      const data::GroundRemovalOptions& ground, const std::string& path);

}  // namespace sceneflow::cli
