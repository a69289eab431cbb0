#include "sceneflow/infer/stream.hpp"

#include <omp.h>

#include "sceneflow/core/error.hpp"
#include "sceneflow/core/parallel.hpp"
#include "sceneflow/io/poses.hpp"
#include "sceneflow/registration/ego_motion.hpp"

namespace sceneflow::infer {

LabelFreeStream::LabelFreeStream(StreamOptions options) : options_(std::move(options)), odometry_(options_.odometry) {
  if (options_.ground.method == data::GroundRemoval::kLabels) {
    throw core::ConfigError("ground", "a stream finds the ground from each sweep's points: labels are not streamed");
  }
  if (uses_test_time(options_.refine.method)) {
    throw core::ConfigError("refine", to_string(options_.refine.method) + " fine-tunes a network: a label-free stream has none");
  }
}

LabelFreeStream::~LabelFreeStream() { finish_map_index(); }

void LabelFreeStream::finish_map_index() {
  if (map_indexer_.joinable()) map_indexer_.join();
}

std::optional<StreamPair> LabelFreeStream::push(core::Points sweep) {
  if (sweep.rows() == 0) throw core::Error("inference: a frame of the pair is empty");
  finish_map_index();
  const bool clusters = options_.concurrent && uses_clusters(options_.refine.method);
  const bool pairs = previous_.has_value();

  // The sweep's own stages (ground, its clusters, as frame 2 its kd-tree) and its registration onto the map do
  // not depend on each other: side by side on two cores, each on one (nested parallel regions run on one thread).
  Sweep current;
  std::optional<registration::PointIndex> index2;
  registration::Odometry::Located located;
  const auto own_stages = [&] {
    current.non_ground = data::non_ground(sweep, options_.ground);
    if (current.non_ground.empty() || !clusters) return;
    // The rows the clusters step refines (non_ground's indices are ascending, as refine_prediction's are).
    core::Points points = core::select_rows(sweep, current.non_ground);
    current.clusters = registration::cluster_frame(points, options_.refine.clusters);
    if (pairs) index2.emplace(std::move(points));
  };
  const auto registration = [&] { located = odometry_.locate(sweep); };
  if (options_.concurrent) {
    core::run_both(own_stages, registration);
  } else {
    own_stages();
    if (!current.non_ground.empty()) registration();
  }
  if (current.non_ground.empty()) throw core::Error("inference: no points left after ground removal");
  // Added only once the sweep is known to be usable, so that a bad sweep leaves the odometry as it was.
  last_step_ = odometry_.accept(std::move(located));
  current.points = std::move(sweep);
  current.pose = last_step_.pose;
  // The map's kd-tree for the next sweep is built beside this pair's refinement, which does not touch the odometry
  // (on one thread, or one stage after another, the next locate() builds it).
  if (options_.concurrent && omp_get_max_threads() > 1) map_indexer_ = std::thread([this] { odometry_.index_map(); });
  if (!pairs) {
    previous_ = std::move(current);
    return std::nullopt;
  }
  StreamPair out;
  out.pair.pos1 = std::move(previous_->points);  // replaced by the current sweep below
  out.pair.pos2 = current.points;
  out.pair.ego_motion = io::relative_motion(previous_->pose, current.pose);  // as the pair-by-pair path has it
  registration::EgoMotionOptions poses;
  poses.source = registration::EgoMotion::kPoses;
  out.prediction = predict_rigid(out.pair, previous_->non_ground, current.non_ground, poses);
  registration::ClusterFrames frames;
  if (clusters) {
    frames.clusters1 = &previous_->clusters;
    frames.clusters2 = &current.clusters;
    frames.index2 = &*index2;
  }
  try {
    refine_prediction(out.pair, out.prediction, options_.ground, options_.refine, clusters ? &frames : nullptr);
  } catch (...) {
    previous_ = std::move(current);
    throw;
  }
  previous_ = std::move(current);
  return out;
}

}  // namespace sceneflow::infer
