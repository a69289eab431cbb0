#pragma once
/// The pipeline of one pair as `infer` and `eval` run it, and as the C++ and Python APIs call it: ground, ego
/// motion, the network (or the rigid ego flow without one), the refinements, and optionally all of it between
/// deskewed frames. The stages are those of docs/architecture.md; this object holds their options and the network
/// and runs them in order.

#include <optional>

#include "sceneflow/core/point_cloud.hpp"
#include "sceneflow/infer/predict.hpp"
#include "sceneflow/infer/refine.hpp"
#include "sceneflow/nn/flownet3d.hpp"

namespace sceneflow::infer {

struct PipelineOptions {
  InferenceOptions inference;  ///< ground, ego motion, and the network's protocol and domain
  RefineOptions refine;        ///< the per-pair refinements after the flow
  /// Estimate the flow between frames deskewed by the pipeline's own ego motion and give it for the points as
  /// recorded (`--deskew-flow`): the sensor's sweep rate (Hz). Empty: the frames as recorded.
  std::optional<double> deskew_sweep_rate_hz;
};

class Pipeline {
 public:
  /// `model` (may be null: the rigid ego flow, refined) must outlive the pipeline. Throws core::ConfigError
  /// naming the option for a pipeline that cannot run: no model and no ego motion, test-time training without a
  /// model, deskewing without an ego motion, a deskew rate that is not positive.
  explicit Pipeline(PipelineOptions options, nn::FlowNet3D* model = nullptr);

  /// The flow of every point of `pair`'s frame 1, with its masks and ego motion. Throws core::Error as the stages
  /// do (empty frames, frames the ground removal leaves empty, bad shapes).
  FlowPrediction run(const core::FramePair& pair) const;

  const PipelineOptions& options() const { return options_; }
  nn::FlowNet3D* model() const { return model_; }

 private:
  FlowPrediction run_as_recorded(const core::FramePair& pair) const;

  PipelineOptions options_;
  nn::FlowNet3D* model_;
};

}  // namespace sceneflow::infer
