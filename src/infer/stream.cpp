#include "sceneflow/infer/stream.hpp"

#include "sceneflow/core/error.hpp"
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
  const registration::OdometryStep step = odometry_.register_sweep(sweep);
  last_step_ = step;
  Sweep current{std::move(sweep), std::move(non_ground), step.pose};
  if (!previous_) {
    previous_ = std::move(current);
    return std::nullopt;
  }
  StreamPair out;
  out.pair.pos1 = previous_->points;
  out.pair.pos2 = current.points;
  // pose_j⁻¹·pose_i, sensor-i coordinates to sensor-j ones, with the rigid inverse [Rᵀ −Rᵀt] as io::relative_motion
  // computes it for the pair-by-pair path, so that both give the same flow to the last bit.
  Eigen::Matrix4d inverse = Eigen::Matrix4d::Identity();
  const Eigen::Matrix3d rt = current.pose.topLeftCorner<3, 3>().transpose();
  inverse.topLeftCorner<3, 3>() = rt;
  inverse.topRightCorner<3, 1>() = -rt * current.pose.topRightCorner<3, 1>();
  out.pair.ego_motion = inverse * previous_->pose;
  // predict_rigid under the poses, from the ground masks found when each sweep arrived.
  FlowPrediction& p = out.prediction;
  const auto n = static_cast<std::size_t>(out.pair.pos1.rows());
  p.predicted.assign(n, 1);
  p.ground.assign(n, 1);
  for (const std::int64_t i : previous_->non_ground) p.ground[static_cast<std::size_t>(i)] = 0;
  const registration::RigidMotion motion = registration::RigidMotion::from_matrix(*out.pair.ego_motion);
  p.flow = registration::ego_flow(out.pair.pos1, motion);
  p.ego_motion = motion;
  p.non_ground2 = current.non_ground;
  refine_prediction(out.pair, p, options_.ground, options_.refine);
  previous_ = std::move(current);
  return out;
}

}  // namespace sceneflow::infer
