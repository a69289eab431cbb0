#include "sceneflow/infer/stream.hpp"

#include "sceneflow/core/error.hpp"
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

std::optional<StreamPair> LabelFreeStream::push(core::Points sweep) {
  if (sweep.rows() == 0) throw core::Error("inference: a frame of the pair is empty");
  data::Indices non_ground = data::non_ground(sweep, options_.ground);
  if (non_ground.empty()) throw core::Error("inference: no points left after ground removal");
  // Registered only once the sweep is known to be usable, so that a bad sweep leaves the odometry as it was.
  last_step_ = odometry_.register_sweep(sweep);
  Sweep current{std::move(sweep), std::move(non_ground), last_step_.pose};
  if (!previous_) {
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
  refine_prediction(out.pair, out.prediction, options_.ground, options_.refine);
  previous_ = std::move(current);
  return out;
}

}  // namespace sceneflow::infer
