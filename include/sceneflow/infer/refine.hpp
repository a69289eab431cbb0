#pragma once
/// Per-pair refinement of a flow estimate, after the network (or a baseline) has produced it: a few more
/// milliseconds per pair spent on the pair itself. `clusters`: the rigid-cluster refinement of
/// registration/clusters.hpp on the non-ground points of both frames.

#include <string>

#include "sceneflow/core/point_cloud.hpp"
#include "sceneflow/data/transforms.hpp"
#include "sceneflow/infer/predict.hpp"
#include "sceneflow/registration/clusters.hpp"

namespace sceneflow::infer {

enum class Refinement { kNone, kClusters };

/// "none" or "clusters"; anything else is a core::ConfigError naming `key` (the option or config key).
Refinement parse_refinement(const std::string& text, const std::string& key);
std::string to_string(Refinement refinement);

struct RefineOptions {
  Refinement method = Refinement::kNone;
  registration::ClusterRefinementOptions clusters;
};

/// Refines `prediction` (of `pair`) in place: the predicted non-ground frame-1 points are refined against the
/// non-ground frame-2 points, ground removed by `ground` as for the prediction; ground points and points
/// without a prediction keep their flow. Returns what the clusters refinement did (zeros for none).
registration::ClusterRefinementStats refine_prediction(const core::FramePair& pair, FlowPrediction& prediction,
                                                       const data::GroundRemovalOptions& ground,
                                                       const RefineOptions& options);

}  // namespace sceneflow::infer
