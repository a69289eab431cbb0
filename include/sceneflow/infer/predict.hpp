#pragma once
/// Scene flow for every point of a frame, from a network that sees a fixed
/// number of points: by subsampling and interpolating, or by the authors'
/// consecutive index windows.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "sceneflow/core/point_cloud.hpp"
#include "sceneflow/data/features.hpp"
#include "sceneflow/data/transforms.hpp"
#include "sceneflow/nn/flownet3d.hpp"
#include "sceneflow/registration/ego_motion.hpp"
#include "sceneflow/registration/rigid_motion.hpp"

namespace sceneflow::infer {

/// How a full-resolution cloud is fed to a network of `num_points` inputs.
enum class Protocol {
  /// Subsample both frames to num_points (FPS or random), predict, and carry
  /// the flow to every frame-1 point by three-nearest-neighbour inverse-distance
  /// interpolation from the sampled points.
  kInterpolate,
  /// The authors' KITTI evaluation: windows pos1[i:i+n] with pos2[i:i+n] for
  /// i = 0, n, 2n, ... while both windows are full; the tail is not predicted.
  kChunks,
  /// As kChunks, plus one last window aligned to the end of each cloud, so that
  /// every frame-1 point gets a flow (points in two windows keep the first).
  kChunksAll,
  /// Local patches at the sweep's own density (for models trained with `sampling: patch`): seeds by
  /// farthest-point sampling of frame 1 (2·N1/N of them), each patch the num_points frame-1 and frame-2
  /// points nearest its seed, centred on its frame-1 mean; a point takes the flow of the patch whose seed is
  /// nearest, and a point in no patch the interpolated flow of its three nearest predicted points.
  kPatches,
};

/// Parses "interpolate", "chunks", "chunks-all", "patches"; throws core::ConfigError naming `key`.
Protocol parse_protocol(const std::string& text, const std::string& key = "protocol");
std::string to_string(Protocol protocol);

enum class Sampling { kFarthestPoint, kRandom };
Sampling parse_sampling(const std::string& text, const std::string& key = "sampling");

/// What ground points get when ground is removed before inference.
enum class GroundFlow {
  kRigid,  ///< the rigid motion fitted (least squares) to the predicted flow of the other points
  kZero,
};
GroundFlow parse_ground_flow(const std::string& text, const std::string& key = "ground_flow");

/// Ground removal switched off.
inline data::GroundRemovalOptions no_ground_removal() {
  data::GroundRemovalOptions options;
  options.method = data::GroundRemoval::kNone;
  return options;
}

struct InferenceOptions {
  Protocol protocol = Protocol::kInterpolate;
  std::int64_t num_points = 2048;  ///< points per frame the network sees (the paper's N)
  Sampling sampling = Sampling::kFarthestPoint;
  std::int64_t batch_size = 8;     ///< windows run together in one forward pass
  std::uint64_t seed = 0;          ///< random sampling and padding
  data::GroundRemovalOptions ground = no_ground_removal();
  GroundFlow ground_flow = GroundFlow::kRigid;
  /// Ego-motion compensation before the network (registration/ego_motion.hpp): with a source other than none,
  /// the network sees frame 2 mapped into frame 1 and predicts the residual, the output is the full flow, and
  /// the ground points get the ego flow T·p − p.
  registration::EgoMotionOptions ego;
  /// The network's domain, as its training data was cropped: non-ground frame-1 and frame-2 points within
  /// this horizontal range (m; 0: any) and within ±fov_deg/2 of +x (360: all around) are fed to it; the other
  /// non-ground points get what the ground gets (the ego flow when compensated).
  double max_range_m = 0.0;
  double fov_deg = 360.0;
  /// For a model with a motion gate: points whose gate (the sigmoid that scales their flow) is below this get
  /// no residual at all, the rest keep the gated flow. 0: the soft gate as trained. Needs a gated model.
  double gate_threshold = 0.0;
  /// Network passes: each pass after the first moves the frame-1 points by the flow so far and adds the flow
  /// the network predicts from there to frame 2 (each pass under the same protocol), so a point that moved
  /// farther than the flow embedding reaches can be matched once the first pass has brought it closer.
  int passes = 1;
  /// Per-point features: none (zeros) or color (the pair's colours, for a model trained with data.features
  /// color; a pair without colours is then an error).
  data::InputFeatures features = data::InputFeatures::kNone;
  std::string device = "cpu";
};

/// Flow for the frame-1 points of a pair.
struct FlowPrediction {
  core::Points flow;                  ///< [N1,3]; zero where not predicted
  std::vector<std::uint8_t> predicted;  ///< [N1] 1 where the network (or the ground rule) gave a flow
  std::vector<std::uint8_t> ground;     ///< [N1] 1 for points removed as ground before inference
  /// [N1] 1 where the network gave the flow itself; its ground and the points outside its range and field of
  /// view get the ego motion's (or a rigid) flow. Empty for a flow made without a network.
  std::vector<std::uint8_t> from_network;
  /// The ego motion T the network's input was compensated by (absent without compensation).
  std::optional<registration::RigidMotion> ego_motion;
  /// How well that ego motion registers the sweeps, where it was registered (ICP; absent for poses).
  std::optional<registration::RegistrationFit> ego_fit;
  /// The rows of frame 2 the ground rule kept, where the prediction found them (the refinement then does not look
  /// for frame 2's ground again; empty: not found).
  data::Indices non_ground2;
};

/// Runs `model` (switched to eval mode, no gradients) on the pair. Both
/// frames are centred on the mean of the (non-ground) frame-1 points, as the
/// authors' loaders do; with options.ego, frame 2 is first compensated by the
/// ego motion and the residual the network predicts is composed with it.
/// Throws core::Error on an empty frame, or when ego motion `poses` is asked
/// for and the pair has none.
FlowPrediction predict_flow(nn::FlowNet3D& model, const core::FramePair& pair, const InferenceOptions& options);

/// What the network sees of a pair under `options`, before any protocol: the non-ground points of both frames,
/// frame 2 compensated by the ego motion, those within the network's range and field of view, centred on the
/// mean of frame 1's.
struct NetworkInput {
  data::Indices keep1, keep2;      ///< non-ground rows of pair.pos1 / pair.pos2
  data::Indices domain1, domain2;  ///< rows of keep1 / keep2 within the network's domain
  core::Points pos1, pos2;         ///< the domain points, centred (frame 2 compensated)
  core::Points uncentred1;         ///< pos1 before centring
  /// The domain points' colours, with options.features color (else empty)
  std::optional<core::Points> color1, color2;
  std::optional<registration::RigidMotion> ego;  ///< with compensation
  std::optional<registration::RegistrationFit> ego_fit;  ///< its fit, where it was registered
  /// The kd-tree ICP registered onto: over the keep2 rows of pair.pos2 as recorded (not compensated), in keep2's
  /// order, kept for the stages after the network that query the same points (the clusters); null without ICP.
  std::shared_ptr<const registration::PointIndex> index2;
  /// What `wanted` asks of the network at a point.
  enum Want : std::uint8_t {
    kNotWanted = 0,         ///< nothing (e.g. a cluster the ego motion explains: the refinement gives it the ego
                            ///< motion whatever its flow): the ego flow, as outside the domain
    kWanted = 1,            ///< its flow: patches are seeded until every such point is in one
    kWantedIfCovered = 2,   ///< the network's flow where a patch seeded for the kWanted points holds it, else the
                            ///< ego flow (e.g. a point in no cluster: alone, it is not worth a patch of its own)
  };
  /// [domain1.size()] a Want per domain point; empty: every domain point kWanted, patches or not. A mask needs the
  /// patch protocol and an ego motion.
  std::vector<std::uint8_t> wanted;
};

/// The input of predict_flow (ground removal, ego motion, domain, centring). Throws as predict_flow does.
NetworkInput network_input(const core::FramePair& pair, const InferenceOptions& options);

/// What network_input computes first, where a caller has it already: the non-ground rows of both frames, and for
/// the ICP ego motion a kd-tree over frame 2's (null: built there), e.g. built beside other work on the frames.
struct NetworkFrames {
  data::Indices keep1, keep2;
  std::shared_ptr<const registration::PointIndex> index2;  ///< over pair.pos2's keep2 rows, in that order
};

/// The non-ground rows of both frames under options.ground (both at once), without the kd-tree. Throws
/// core::Error for an empty frame, or one left empty.
NetworkFrames network_frames(const core::FramePair& pair, const InferenceOptions& options);

/// network_input from `frames`. Throws core::Error where they do not fit the pair (rows out of range, a kd-tree
/// of another size), otherwise as network_input does.
NetworkInput network_input(const core::FramePair& pair, const InferenceOptions& options, NetworkFrames frames);

/// predict_flow on an input already prepared by network_input(pair, options): e.g. to run several networks, or
/// one fine-tuned on the pair, without registering the frames again.
FlowPrediction predict_flow(nn::FlowNet3D& model, const core::FramePair& pair, const NetworkInput& input,
                            const InferenceOptions& options);

/// The rigid motion type and its fit live in registration; kept here under their old names.
using registration::fit_rigid_motion;
using registration::RigidMotion;

}  // namespace sceneflow::infer
