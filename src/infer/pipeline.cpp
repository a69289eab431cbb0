#include "sceneflow/infer/pipeline.hpp"

#include <cmath>
#include <memory>
#include <utility>

#include "sceneflow/core/error.hpp"
#include "sceneflow/core/parallel.hpp"
#include "sceneflow/infer/deskew.hpp"

namespace sceneflow::infer {

NetworkScope parse_network_scope(const std::string& text, const std::string& key) {
  if (text == "everywhere") return NetworkScope::kEverywhere;
  if (text == "unexplained") return NetworkScope::kUnexplained;
  throw core::ConfigError(key, "unknown network scope '" + text + "' (expected everywhere or unexplained)");
}

std::string to_string(NetworkScope scope) { return scope == NetworkScope::kUnexplained ? "unexplained" : "everywhere"; }

Pipeline::Pipeline(PipelineOptions options, nn::FlowNet3D* model) : options_(std::move(options)), model_(model) {
  const bool ego = options_.inference.ego.source != registration::EgoMotion::kNone;
  if (model_ == nullptr && !ego) {
    throw core::ConfigError("model", "give a model, or an ego motion (icp, poses) for the rigid flow without a network");
  }
  if (model_ == nullptr && uses_test_time(options_.refine.method)) {
    throw core::ConfigError("refine", to_string(options_.refine.method) + " fine-tunes the network: it needs a model");
  }
  if (options_.network_scope == NetworkScope::kUnexplained) {
    const auto needs = [](const std::string& what) {
      throw core::ConfigError("network_scope", "unexplained needs " + what);
    };
    if (model_ == nullptr) needs("a model");
    if (!ego) needs("an ego motion (icp, poses)");
    if (options_.inference.protocol != Protocol::kPatches) needs("the patch protocol");
    if (!uses_clusters(options_.refine.method) || uses_test_time(options_.refine.method)) {
      needs("the clusters refinement without test-time training");
    }
    if (!(options_.refine.clusters.static_score > 0)) needs("a cluster static score (--cluster-static-score)");
  }
  if (options_.deskew_sweep_rate_hz) {
    if (!ego) throw core::ConfigError("deskew_flow", "deskews by the pipeline's ego motion: give an ego motion");
    if (!(std::isfinite(*options_.deskew_sweep_rate_hz) && *options_.deskew_sweep_rate_hz > 0)) {
      throw core::ConfigError("sweep_rate", "must be a positive rate (Hz)");
    }
  }
}

FlowPrediction Pipeline::run_where_unexplained(const core::FramePair& pair) const {
  const registration::ClusterRefinementOptions& clusters = options_.refine.clusters;
  // The frames as the clusters step sees them: the non-ground points (the rows it refines, ascending), uncompensated.
  // Frame 1's clusters are made beside frame 2's kd-tree, which ICP then registers onto.
  NetworkFrames given = network_frames(pair, options_.inference);
  const core::Points points1 = core::select_rows(pair.pos1, given.keep1);
  registration::FrameClusters clusters1;
  core::run_both([&] { clusters1 = registration::cluster_frame(points1, clusters); },
                 [&] {
                   given.index2 =
                       std::make_shared<const registration::PointIndex>(core::select_rows(pair.pos2, given.keep2));
                 });
  const std::shared_ptr<const registration::PointIndex> index2 = given.index2;
  NetworkInput input = network_input(pair, options_.inference, std::move(given));
  registration::ClusterFrames frames;
  frames.clusters1 = &clusters1;
  frames.index2 = index2.get();
  const std::vector<std::uint8_t> explained =
      registration::explained_by_motion(points1, index2->points(), *input.ego, clusters, &frames);
  // The unexplained clusters want the network; a point in no cluster takes its flow where a patch for those holds
  // it, and otherwise the ego flow.
  input.wanted.resize(input.domain1.size());
  for (std::size_t k = 0; k < input.domain1.size(); ++k) {
    const auto row = static_cast<std::size_t>(input.domain1[k]);
    input.wanted[k] = explained[row]                 ? NetworkInput::kNotWanted
                      : clusters1.labels[row] < 0 ? NetworkInput::kWantedIfCovered
                                                  : NetworkInput::kWanted;
  }
  FlowPrediction p = predict_flow(*model_, pair, input, options_.inference);
  refine_prediction(pair, p, options_.inference.ground, options_.refine, &frames);
  return p;
}

FlowPrediction Pipeline::run_as_recorded(const core::FramePair& pair) const {
  if (model_ != nullptr && options_.network_scope == NetworkScope::kUnexplained) return run_where_unexplained(pair);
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
