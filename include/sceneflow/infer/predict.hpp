#pragma once
/// Scene flow for every point of a frame, from a network that sees a fixed
/// number of points: by subsampling and interpolating, or by the authors'
/// consecutive index windows.

#include <cstdint>
#include <string>
#include <vector>

#include "sceneflow/core/point_cloud.hpp"
#include "sceneflow/data/transforms.hpp"
#include "sceneflow/nn/flownet3d.hpp"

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
};

/// Parses "interpolate", "chunks", "chunks-all"; throws core::ConfigError naming `key`.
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
  std::string device = "cpu";
};

/// Flow for the frame-1 points of a pair.
struct FlowPrediction {
  core::Points flow;                  ///< [N1,3]; zero where not predicted
  std::vector<std::uint8_t> predicted;  ///< [N1] 1 where the network (or the ground rule) gave a flow
  std::vector<std::uint8_t> ground;     ///< [N1] 1 for points removed as ground before inference
};

/// Runs `model` (switched to eval mode, no gradients) on the pair. Both
/// frames are centred on the mean of the (non-ground) frame-1 points, as the
/// authors' loaders do. Throws core::Error on an empty frame.
FlowPrediction predict_flow(nn::FlowNet3D& model, const core::FramePair& pair, const InferenceOptions& options);

/// Least-squares rigid motion (Kabsch) taking `from` onto `to`, both [N,3]:
/// returns R (3x3) and t with to ≈ R from + t. N >= 3 and not collinear for a
/// unique answer; fewer points give the pure translation of their means.
struct RigidMotion {
  Eigen::Matrix3f rotation = Eigen::Matrix3f::Identity();
  Eigen::Vector3f translation = Eigen::Vector3f::Zero();
  core::Points apply(const core::Points& points) const;
};
RigidMotion fit_rigid_motion(const core::Points& from, const core::Points& to);

}  // namespace sceneflow::infer
