#pragma once
/// The pipeline of one pair as `infer` and `eval` run it, and as the C++ and Python APIs call it: ground, ego
/// motion, the network (or the rigid ego flow without one), the refinements, and optionally all of it between
/// deskewed frames. The stages are those of docs/architecture.md; this object holds their options and the network
/// and runs them in order.

#include <optional>
#include <string>

#include "sceneflow/core/point_cloud.hpp"
#include "sceneflow/infer/predict.hpp"
#include "sceneflow/infer/refine.hpp"
#include "sceneflow/nn/flownet3d.hpp"

namespace sceneflow::infer {

/// Where the network runs (`--network-scope`).
enum class NetworkScope {
  kEverywhere,   ///< on every point of its domain
  /// Only on the clusters the ego motion does not explain (registration::explained_by_motion: within the clusters
  /// step's static_score, or wider than its max_extent), which the refinement would give the ego motion whatever
  /// the network said; the other points get the ego flow. Needs a model, an ego motion, the patch protocol and
  /// the clusters step with a static score.
  kUnexplained,
};
/// Parses "everywhere" and "unexplained"; throws core::ConfigError naming `key`.
NetworkScope parse_network_scope(const std::string& text, const std::string& key = "network_scope");
std::string to_string(NetworkScope scope);

struct PipelineOptions {
  InferenceOptions inference;  ///< ground, ego motion, and the network's protocol and domain
  RefineOptions refine;        ///< the per-pair refinements after the flow
  /// Estimate the flow between frames deskewed by the pipeline's own ego motion and give it for the points as
  /// recorded (`--deskew-flow`): the sensor's sweep rate (Hz). Empty: the frames as recorded.
  std::optional<double> deskew_sweep_rate_hz;
  NetworkScope network_scope = NetworkScope::kEverywhere;  ///< where the network runs
};

class Pipeline {
 public:
  /// `model` (may be null: the rigid ego flow, refined) must outlive the pipeline. Throws core::ConfigError
  /// naming the option for a pipeline that cannot run: no model and no ego motion, test-time training without a
  /// model, deskewing without an ego motion, a deskew rate that is not positive, a network scope it lacks the
  /// parts for.
  explicit Pipeline(PipelineOptions options, nn::FlowNet3D* model = nullptr);

  /// The flow of every point of `pair`'s frame 1, with its masks and ego motion. Throws core::Error as the stages
  /// do (empty frames, frames the ground removal leaves empty, bad shapes).
  FlowPrediction run(const core::FramePair& pair) const;

  const PipelineOptions& options() const { return options_; }
  nn::FlowNet3D* model() const { return model_; }

 private:
  FlowPrediction run_as_recorded(const core::FramePair& pair) const;
  FlowPrediction run_where_unexplained(const core::FramePair& pair) const;

  PipelineOptions options_;
  nn::FlowNet3D* model_;
};

}  // namespace sceneflow::infer
