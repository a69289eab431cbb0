#pragma once
/// The label-free pipeline over a sequence, sweep by sweep, for a robot beside its sensor: each sweep is read once
/// and its ground found once (it is frame 2 of one pair and frame 1 of the next), the sequence odometry keeps its
/// state from sweep to sweep, and each pair's flow is the odometry's rigid flow refined per pair. The flows are
/// those of predict_rigid followed by refine_prediction on each pair with the odometry's motion as its poses, the
/// way `infer LOG_DIR --ego-motion odometry` makes them pair by pair.

#include <Eigen/Core>
#include <optional>
#include <thread>

#include "sceneflow/core/point_cloud.hpp"
#include "sceneflow/data/transforms.hpp"
#include "sceneflow/infer/predict.hpp"
#include "sceneflow/infer/refine.hpp"
#include "sceneflow/registration/clusters.hpp"
#include "sceneflow/registration/odometry.hpp"

namespace sceneflow::infer {

struct StreamOptions {
  data::GroundRemovalOptions ground;     ///< by the sweep's own points (not labels or a map)
  registration::OdometryOptions odometry;
  RefineOptions refine;                  ///< rigid and clusters steps (no network, so no tto)
  /// Each sweep's ground and clusters beside its odometry, the map's kd-tree for the next sweep beside the pair's
  /// refinement, and each sweep's clusters kept from the pair where it is frame 2 for the one where it is frame 1.
  /// False: one stage after another, each pair clustering both of its frames (the same flows, more time).
  bool concurrent = true;
};

/// One pair of the stream: frame 1 the previous sweep, frame 2 the one just pushed, ego_motion the odometry's.
struct StreamPair {
  core::FramePair pair;
  FlowPrediction prediction;
};

class LabelFreeStream {
 public:
  /// Throws core::ConfigError for ground removal by labels or a map, and for a refinement that needs a network.
  explicit LabelFreeStream(StreamOptions options);
  ~LabelFreeStream();
  LabelFreeStream(const LabelFreeStream&) = delete;
  LabelFreeStream& operator=(const LabelFreeStream&) = delete;

  /// The next sweep [N,3] in its sensor frame. Returns the flow of the previous sweep's points to it, or nothing
  /// for the first sweep. Throws core::Error for an empty sweep or one the ground removal leaves empty; the
  /// stream is then unchanged, and the next sweep pairs with the last good one.
  std::optional<StreamPair> push(core::Points sweep);

  /// The odometry's world-from-sensor poses of the sweeps so far.
  const std::vector<Eigen::Matrix4d>& poses() const { return odometry_.poses(); }
  /// What the odometry did with the last sweep pushed (its threshold and correspondences: its fit).
  const registration::OdometryStep& last_step() const { return last_step_; }

 private:
  struct Sweep {
    core::Points points;
    data::Indices non_ground;
    registration::FrameClusters clusters;  // of the non-ground points (concurrent streams with clusters)
    Eigen::Matrix4d pose = Eigen::Matrix4d::Identity();
  };
  void finish_map_index();

  StreamOptions options_;
  registration::Odometry odometry_;
  registration::OdometryStep last_step_;
  std::optional<Sweep> previous_;
  std::thread map_indexer_;  // builds the odometry map's kd-tree for the next sweep
};

}  // namespace sceneflow::infer
