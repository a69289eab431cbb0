#pragma once
/// Scene-flow evaluation over a labeled dataset: EPE3D, ACC(0.05), ACC(0.1) and Outliers, per point over the
/// whole set (the paper's way) and as per-scene means, for all scored points and split into moving and static
/// ones, the three-way EPE of the 2023 Argoverse 2 challenge (three_way.hpp) and the bucketed normalized EPE of
/// the 2024 one (bucketed.hpp); with a model under an inference
/// protocol, a per-pair optimisation (NSFP) or a trivial baseline (zero flow, ICP rigid motion).

#include <array>
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "sceneflow/core/point_cloud.hpp"
#include "sceneflow/core/progress.hpp"
#include "sceneflow/eval/bucketed.hpp"
#include "sceneflow/eval/label_free.hpp"
#include "sceneflow/eval/moving_points.hpp"
#include "sceneflow/eval/three_way.hpp"
#include "sceneflow/infer/nsfp.hpp"
#include "sceneflow/infer/predict.hpp"
#include "sceneflow/infer/refine.hpp"
#include "sceneflow/metrics/flow_metrics.hpp"
#include "sceneflow/nn/flownet3d.hpp"
#include "sceneflow/registration/fit_quality.hpp"
#include "sceneflow/registration/icp.hpp"

namespace sceneflow::eval {

/// Produces the flow of a pair (and says which points it predicted and which it removed as ground).
using Predictor = std::function<infer::FlowPrediction(const core::FramePair& pair)>;

/// The network under `options` (protocol, N, ground removal, device) via infer::predict_flow.
Predictor model_predictor(nn::FlowNet3D model, infer::InferenceOptions options);
/// Zero flow for every point; points removed by `ground` are flagged as ground.
Predictor zero_flow_predictor(data::GroundRemovalOptions ground);
/// The rigid motion of ICP from the non-ground pos1 onto the non-ground pos2 (registration::estimate_ego_motion_fit
/// under `ego`, whose source is set to kIcp), applied to every point; the prediction carries it as its ego motion
/// (the default of the cluster refinement) and its fit.
Predictor icp_predictor(data::GroundRemovalOptions ground, registration::EgoMotionOptions ego = {});

/// Neural Scene Flow Prior (infer/nsfp.hpp) fitted to the non-ground points of both frames, every non-ground
/// point scored at full resolution; ground points are flagged as ground.
Predictor nsfp_predictor(data::GroundRemovalOptions ground, infer::NsfpOptions options = {});

/// The estimate `name` that another method stored with the pair (FramePair::estimates, e.g. "est_flow"): the
/// points it has a finite estimate for are predicted, the rest are not scored. Throws core::Error for a pair
/// without that estimate.
Predictor stored_flow_predictor(data::GroundRemovalOptions ground, std::string name);

/// One constant flow for every point (the "mean-flow" reference: a training split's mean flow).
Predictor constant_flow_predictor(data::GroundRemovalOptions ground, Eigen::Vector3f flow);
/// The mean ground-truth flow over the non-ground points of the pair files (point-weighted over all of
/// them). Throws core::FileError naming a file without flow or with no non-ground point.
Eigen::Vector3f mean_flow(const std::vector<std::string>& files, const data::GroundRemovalOptions& ground);
/// Uses labels: each scene's own mean ground-truth flow over its non-ground points, for every point (the
/// best single translation per scene).
Predictor oracle_translation_predictor(data::GroundRemovalOptions ground);
/// Uses labels: the rigid motion fitted (least squares) to the ground-truth flow of the scene's static
/// non-ground points (label "moving" = 0, else the ego-residual rule of moving_points), for every point: the
/// exact ego motion, with moving objects left at it (and carried as the prediction's ego motion).
Predictor oracle_rigid_predictor(data::GroundRemovalOptions ground, float moving_threshold = 0.05f);

/// `inner` followed by the per-pair refinement `options` (infer/refine.hpp), frame-2 ground removed by `ground`.
Predictor refined_predictor(Predictor inner, data::GroundRemovalOptions ground, infer::RefineOptions options);

/// Metrics of one subset of points.
struct SubsetSummary {
  metrics::FlowErrorSums per_point;  ///< totals over every scored point of every scene
  std::int64_t scenes = 0;           ///< scenes with at least one scored point in the subset
  double scene_epe = 0;              ///< per-scene means over those scenes
  double scene_acc_strict = 0;
  double scene_acc_relaxed = 0;
  double scene_outliers = 0;

  nlohmann::json to_json() const;
};

/// The moving points split by the length of their own motion, |d* − (T·p − p)| with T the sensor's motion: the
/// pair's poses where it has them, else the rigid motion the ground truth's static points follow
/// (fitted_ego_motion). Bin k holds lengths in [edges[k], edges[k+1]) m, the last one everything longer. Where a
/// method's error on moving objects comes from: slow movers that look static, or fast ones beyond a matcher's reach.
inline constexpr std::array<double, 5> kObjectMotionBinEdges = {0.0, 0.25, 0.5, 1.0, 1.5};

/// A method's ego motion on one pair: how well it registers the sweeps (where it was registered) and, where the pair
/// carries the sensor's poses, how far it is off.
struct EgoMotionCheck {
  std::optional<registration::RegistrationFit> fit;
  bool poor = false;  ///< registration::is_poor of the fit (the warning `infer` gives)
  /// m: mean over the scored points p of |T̂·p − T·p|, T̂ the method's ego motion and T the pair's poses.
  std::optional<double> error;
};

/// The check as JSON and back (eval --json, the journal); from_json throws core::Error on a malformed record.
nlohmann::json ego_check_to_json(const EgoMotionCheck& check);
EgoMotionCheck ego_check_from_json(const nlohmann::json& j);

/// A pair's error above this (m) counts as a wrong ego motion in EvalResult.
inline constexpr double kWrongEgoMotion = 0.2;

struct SceneResult {
  std::string name;
  metrics::FlowErrorSums all, moving, statics;
  /// The moving points in kObjectMotionBinEdges' bins; empty when the scene has no moving/static split or no
  /// ego motion could be fitted to its ground truth.
  std::vector<metrics::FlowErrorSums> moving_by_motion;
  MotionSource motion = MotionSource::kNone;
  std::optional<ThreeWayResult> three_way;  ///< when the pair has foreground labels (three_way.hpp)
  std::optional<BucketedSums> bucketed;     ///< when the pair has per-point classes (bucketed.hpp)
  std::optional<LabelFreeSums> label_free;  ///< when measured (label_free.hpp): every pair of an unlabeled log
  std::optional<EgoMotionCheck> ego;        ///< when the method had an ego motion
};

struct EvalOptions {
  float moving_threshold = 0.05f;  ///< m; see moving_points()
  bool drop_non_finite = false;
  ThreeWayOptions three_way;
  BucketedOptions bucketed;
  registration::FitQualityOptions ego_fit;  ///< what counts as a poor ego-motion fit
};

struct EvalResult {
  std::vector<SceneResult> scenes;
  SubsetSummary all, moving, statics;
  /// Per point over the scenes that have them (SceneResult::moving_by_motion); empty when none has.
  std::vector<metrics::FlowErrorSums> moving_by_motion;
  std::int64_t motion_bin_scenes = 0;  ///< scenes with moving_by_motion
  std::int64_t split_scenes = 0;  ///< scenes with a moving/static split
  ThreeWayResult three_way;       ///< point-weighted over the scenes that have one
  std::int64_t three_way_scenes = 0;
  BucketedSums bucketed;  ///< point-weighted over the scenes that have one
  std::int64_t bucketed_scenes = 0;
  LabelFreeSums label_free;  ///< point-weighted over the scenes that have one
  std::int64_t label_free_scenes = 0;
  /// Ego motion: pairs with a fit, of which poor; the mean inlier share; pairs with a known error, its mean, the
  /// pairs more than kWrongEgoMotion off, and of those the ones whose fit was poor (the warning caught them).
  std::int64_t ego_fit_scenes = 0, ego_poor = 0;
  double ego_inlier_share = 0;
  std::int64_t ego_error_scenes = 0, ego_wrong = 0, ego_wrong_flagged = 0;
  double ego_error = 0;

  nlohmann::json to_json(bool with_scenes = true) const;
};

/// Scores `predictor` on the pair files: every point the predictor predicted that is not ground is scored,
/// occluded ones included. Throws core::FileError naming a file without ground-truth flow.
EvalResult evaluate(const std::vector<std::string>& files, const Predictor& predictor, const EvalOptions& options = {},
                    const core::ProgressCallback& progress = {});

/// Scores one pair (exposed for tests): `name` labels the scene.
SceneResult evaluate_pair(const core::FramePair& pair, const infer::FlowPrediction& prediction,
                          const EvalOptions& options, const std::string& name);

/// The check of `prediction`'s ego motion on `pair` (absent when it has none): its fit, whether that is poor under
/// `options`, and with `with_error` and the pair's poses, its mean error over the `scored` points [N1].
std::optional<EgoMotionCheck> check_ego_motion(const core::FramePair& pair, const infer::FlowPrediction& prediction,
                                               const std::vector<std::uint8_t>& scored,
                                               const registration::FitQualityOptions& options, bool with_error);

/// Sums the scenes into the per-point and per-scene summaries.
EvalResult summarise(std::vector<SceneResult> scenes);

/// The labeled pair files of a dataset folder, sorted: its *.npz files, or when it has none, the *.npz files
/// of every "ground_truth" folder below it (the nuscenes-like layout). Throws core::FileError when the
/// folder is missing or holds none.
std::vector<std::string> list_pair_files(const std::string& folder);

}  // namespace sceneflow::eval
