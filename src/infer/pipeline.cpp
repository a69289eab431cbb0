#include "sceneflow/infer/pipeline.hpp"

#include <cmath>
#include <utility>

#include "sceneflow/core/error.hpp"
#include "sceneflow/infer/deskew.hpp"

namespace sceneflow::infer {

Pipeline::Pipeline(PipelineOptions options, nn::FlowNet3D* model) : options_(std::move(options)), model_(model) {
  const bool ego = options_.inference.ego.source != registration::EgoMotion::kNone;
  if (model_ == nullptr && !ego) {
    throw core::ConfigError("model", "give a model, or an ego motion (icp, poses) for the rigid flow without a network");
  }
  if (model_ == nullptr && uses_test_time(options_.refine.method)) {
    throw core::ConfigError("refine", to_string(options_.refine.method) + " fine-tunes the network: it needs a model");
  }
  if (options_.deskew_sweep_rate_hz) {
    if (!ego) throw core::ConfigError("deskew_flow", "deskews by the pipeline's ego motion: give an ego motion");
    if (!(std::isfinite(*options_.deskew_sweep_rate_hz) && *options_.deskew_sweep_rate_hz > 0)) {
      throw core::ConfigError("sweep_rate", "must be a positive rate (Hz)");
    }
  }
}

FlowPrediction Pipeline::run_as_recorded(const core::FramePair& pair) const {
  if (model_ != nullptr) return predict_refined(*model_, pair, options_.inference, options_.refine);
  FlowPrediction p = predict_rigid(pair, options_.inference.ground, options_.inference.ego);
  refine_prediction(pair, p, options_.inference.ground, options_.refine);
  return p;
}

FlowPrediction Pipeline::run(const core::FramePair& pair) const {
  if (!options_.deskew_sweep_rate_hz) return run_as_recorded(pair);
  const auto motion = deskew_motion(pair, options_.inference.ground, options_.inference.ego);
  if (!motion) throw core::Error("deskewing needs the ego motion, and this pair gives none (no poses)");
  const DeskewedPair d = deskew_pair(pair, *motion, sweeps_per_pair(pair, *options_.deskew_sweep_rate_hz));
  FlowPrediction p = run_as_recorded(d.pair);
  undo_deskew(pair, d, p);
  return p;
}

}  // namespace sceneflow::infer
