#pragma once
/// Per-pair refinement of a flow estimate: more time spent on the pair itself. `clusters`: the rigid-cluster
/// refinement of registration/clusters.hpp on the non-ground points of both frames, after the network (or a
/// baseline) has produced its flow. `tto`: the network fine-tuned on the pair by the paper's self-supervised
/// losses before it predicts (test_time.hpp; networks only). `tto+clusters`: both, in that order. `rigid`: the
/// sensor's motion read off the flow itself (registration/flow_motion.hpp), given exactly to the points that agree
/// with it; without an ego-motion stage it then serves the clusters step as the
/// ego motion (`rigid+clusters`). It uses no frame-2 point: it denoises a flow under the prior that most of a
/// driving scene is still.

#include <string>

#include "sceneflow/core/point_cloud.hpp"
#include "sceneflow/data/transforms.hpp"
#include "sceneflow/infer/predict.hpp"
#include "sceneflow/infer/test_time.hpp"
#include "sceneflow/registration/clusters.hpp"
#include "sceneflow/registration/flow_motion.hpp"

namespace sceneflow::infer {

enum class Refinement { kNone, kClusters, kTto, kTtoClusters, kRigid, kRigidClusters };

/// "none", "clusters", "tto", "tto+clusters", "rigid" or "rigid+clusters"; anything else is a core::ConfigError naming
/// `key` (the option or config key).
Refinement parse_refinement(const std::string& text, const std::string& key);
std::string to_string(Refinement refinement);
/// Whether the refinement fine-tunes the network (so needs one), and whether it ends with the clusters.
bool uses_test_time(Refinement refinement);
bool uses_clusters(Refinement refinement);
/// Whether it starts with the rigid step; refines_flow: whether it changes a flow once made (rigid or clusters).
bool uses_rigid(Refinement refinement);
bool refines_flow(Refinement refinement);

struct RefineOptions {
  Refinement method = Refinement::kNone;
  registration::ClusterRefinementOptions clusters;
  TestTimeOptions tto;
  registration::FlowMotionOptions rigid;
};

/// Refines `prediction` (of `pair`) in place by the rigid and clusters steps of `options` (nothing for none and
/// tto).
/// - The rigid step takes prediction.ego_motion, or where there is none registration::rigid_motion_of_flow of the
///   predicted non-ground points (those the network gave a flow itself, where it says), which then becomes
///   prediction.ego_motion. It gives that motion's flow to the points whose flow agrees with it, to the predicted
///   points the network did not give a flow itself and to the ground points (whatever the ground rule gave them).
/// - In the clusters step the predicted non-ground frame-1 points are refined against the non-ground frame-2
///   points (prediction.non_ground2 where the prediction found them, else ground removed by `ground`, which must be
///   the prediction's rule); ground points and points without a prediction keep
///   their flow. The points the network gave a flow itself (prediction.from_network) are the ones the clusters'
///   min_estimated_motion listens to.
/// `frames` (optional) holds the clusters step's parts computed beforehand, for the rows it refines: the
/// clusters of those frame-1 points, and the clusters and kd-tree of the non-ground frame-2 points.
/// Returns what the clusters refinement did (zeros without it). Throws core::Error when the prediction does not
/// match the pair's frame 1.
registration::ClusterRefinementStats refine_prediction(const core::FramePair& pair, FlowPrediction& prediction,
                                                       const data::GroundRemovalOptions& ground,
                                                       const RefineOptions& options,
                                                       const registration::ClusterFrames* frames = nullptr);

/// The flow without a network: every point moves with the ego motion of `ego` (ICP of the non-ground points, or the
/// pair's poses), the points `ground` removes marked as ground; its ego_motion is set, as the clusters step's
/// default for static structure. Throws core::Error for an empty frame or frame left empty by the ground removal,
/// and as registration::estimate_ego_motion does.
FlowPrediction predict_rigid(const core::FramePair& pair, const data::GroundRemovalOptions& ground,
                             const registration::EgoMotionOptions& ego);

/// The same from the non-ground rows of both frames found already (`keep1`, `keep2`: what data::non_ground gave).
FlowPrediction predict_rigid(const core::FramePair& pair, data::Indices keep1, data::Indices keep2,
                             const registration::EgoMotionOptions& ego);

/// The network's flow under `options`, refined by `refine`: fine-tuned on the pair first for tto, then the
/// clusters step of refine_prediction.
FlowPrediction predict_refined(nn::FlowNet3D& model, const core::FramePair& pair, const InferenceOptions& options,
                               const RefineOptions& refine);

}  // namespace sceneflow::infer
