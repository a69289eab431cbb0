#include "sceneflow/infer/refine.hpp"

#include "sceneflow/core/error.hpp"
#include "sceneflow/registration/ego_motion.hpp"
#include "sceneflow/registration/flow_motion.hpp"

namespace sceneflow::infer {

Refinement parse_refinement(const std::string& text, const std::string& key) {
  if (text == "none") return Refinement::kNone;
  if (text == "clusters") return Refinement::kClusters;
  if (text == "tto") return Refinement::kTto;
  if (text == "tto+clusters") return Refinement::kTtoClusters;
  if (text == "rigid") return Refinement::kRigid;
  if (text == "rigid+clusters") return Refinement::kRigidClusters;
  throw core::ConfigError(
      key, "unknown refinement '" + text + "' (expected none, clusters, tto, tto+clusters, rigid or rigid+clusters)");
}

std::string to_string(Refinement refinement) {
  switch (refinement) {
    case Refinement::kNone: return "none";
    case Refinement::kClusters: return "clusters";
    case Refinement::kTto: return "tto";
    case Refinement::kTtoClusters: return "tto+clusters";
    case Refinement::kRigid:
      return "rigid";
    case Refinement::kRigidClusters:
      return "rigid+clusters";
  }
  return "none";
}

bool uses_test_time(Refinement refinement) {
  return refinement == Refinement::kTto || refinement == Refinement::kTtoClusters;
}

bool uses_clusters(Refinement refinement) {
  return refinement == Refinement::kClusters || refinement == Refinement::kTtoClusters ||
         refinement == Refinement::kRigidClusters;
}

bool uses_rigid(Refinement refinement) {
  return refinement == Refinement::kRigid || refinement == Refinement::kRigidClusters;
}

bool refines_flow(Refinement refinement) { return uses_rigid(refinement) || uses_clusters(refinement); }

FlowPrediction predict_rigid(const core::FramePair& pair, const data::GroundRemovalOptions& ground,
                             const registration::EgoMotionOptions& ego) {
  if (pair.pos1.rows() == 0 || pair.pos2.rows() == 0) throw core::Error("inference: a frame of the pair is empty");
  return predict_rigid(pair, data::non_ground(pair.pos1, ground, data::ground_labels(pair.labels)),
                       data::non_ground(pair.pos2, ground, data::ground_labels(pair.labels2)), ego);
}

FlowPrediction predict_rigid(const core::FramePair& pair, data::Indices keep1, data::Indices keep2,
                             const registration::EgoMotionOptions& ego) {
  if (pair.pos1.rows() == 0 || pair.pos2.rows() == 0) throw core::Error("inference: a frame of the pair is empty");
  if (keep1.empty() || keep2.empty()) throw core::Error("inference: no points left after ground removal");
  const auto n = static_cast<std::size_t>(pair.pos1.rows());
  FlowPrediction p;
  p.predicted.assign(n, 1);
  p.ground.assign(n, 1);
  for (std::int64_t i : keep1) p.ground[static_cast<std::size_t>(i)] = 0;
  const registration::EgoMotionEstimate estimate = registration::estimate_ego_motion_fit(
      pair, core::select_rows(pair.pos1, keep1), core::select_rows(pair.pos2, keep2), ego);
  p.flow = registration::ego_flow(pair.pos1, estimate.motion);
  p.ego_motion = estimate.motion;
  p.ego_fit = estimate.fit;
  p.non_ground2 = std::move(keep2);
  return p;
}

namespace {

// The rigid step: the pipeline's ego motion, or without one the motion the flow of `rows` (those the network
// spoke for, where it says) agrees on, given exactly to the points whose flow agrees with it, and to the rows the
// network did not speak for (outside its range or field of view) and the ground rows, which have no flow of their
// own to keep (the ground rule's fit to the same flow is superseded).
void refine_rigid(const core::Points& pos1, const data::Indices& rows, const data::Indices& ground_rows,
                  FlowPrediction& prediction, const registration::FlowMotionOptions& options) {
  data::Indices fit_rows, other_rows = ground_rows;
  for (std::int64_t i : rows) {
    const bool spoke = prediction.from_network.empty() || prediction.from_network[static_cast<std::size_t>(i)];
    (spoke ? fit_rows : other_rows).push_back(i);
  }
  if (fit_rows.size() < 3) return;
  const core::Points from = core::select_rows(pos1, fit_rows);
  const core::Points flow = core::select_rows(prediction.flow, fit_rows);
  const registration::FlowMotion fit = prediction.ego_motion
                                           ? registration::agreement_with(from, flow, *prediction.ego_motion, options)
                                           : registration::rigid_motion_of_flow(from, flow, options);
  const core::Points rigid = registration::ego_flow(from, fit.motion);
  for (std::size_t k = 0; k < fit_rows.size(); ++k) {
    if (fit.agrees[k]) prediction.flow.row(fit_rows[k]) = rigid.row(static_cast<Eigen::Index>(k));
  }
  const core::Points other = registration::ego_flow(core::select_rows(pos1, other_rows), fit.motion);
  for (std::size_t k = 0; k < other_rows.size(); ++k) {
    prediction.flow.row(other_rows[k]) = other.row(static_cast<Eigen::Index>(k));
  }
  if (!prediction.ego_motion) prediction.ego_motion = fit.motion;
}

}  // namespace

registration::ClusterRefinementStats refine_prediction(const core::FramePair& pair, FlowPrediction& prediction,
                                                       const data::GroundRemovalOptions& ground,
                                                       const RefineOptions& options,
                                                       const registration::ClusterFrames* frames) {
  if (!refines_flow(options.method)) return {};
  const auto n1 = static_cast<std::size_t>(pair.pos1.rows());
  if (prediction.flow.rows() != pair.pos1.rows() || prediction.predicted.size() != n1 ||
      prediction.ground.size() != n1 || (!prediction.from_network.empty() && prediction.from_network.size() != n1)) {
    throw core::Error("refinement: the prediction does not match the pair's frame 1");
  }
  data::Indices rows1;
  for (std::size_t i = 0; i < n1; ++i) {
    if (prediction.predicted[i] && !prediction.ground[i]) rows1.push_back(static_cast<std::int64_t>(i));
  }
  if (uses_rigid(options.method)) {
    data::Indices ground_rows;
    for (std::size_t i = 0; i < n1; ++i) {
      if (prediction.predicted[i] && prediction.ground[i]) ground_rows.push_back(static_cast<std::int64_t>(i));
    }
    refine_rigid(pair.pos1, rows1, ground_rows, prediction, options.rigid);
  }
  if (!uses_clusters(options.method)) return {};
  const data::Indices rows2 = !prediction.non_ground2.empty()
                                  ? prediction.non_ground2
                                  : data::non_ground(pair.pos2, ground, data::ground_labels(pair.labels2));
  // Only a network's own flow says which clusters are still (min_estimated_motion); a flow made without one
  // (a baseline) informs no point, so every cluster is searched.
  std::vector<std::uint8_t> informed(rows1.size(), 0);
  if (prediction.from_network.size() == n1) {
    for (std::size_t k = 0; k < rows1.size(); ++k) {
      informed[k] = prediction.from_network[static_cast<std::size_t>(rows1[k])];
    }
  }
  registration::ClusterRefinementStats stats;
  const core::Points refined = registration::refine_flow_by_clusters(
      core::select_rows(pair.pos1, rows1), core::select_rows(prediction.flow, rows1),
      core::select_rows(pair.pos2, rows2), options.clusters, &stats,
      prediction.ego_motion ? &*prediction.ego_motion : nullptr, &informed, frames);
  for (std::size_t k = 0; k < rows1.size(); ++k) prediction.flow.row(rows1[k]) = refined.row(static_cast<Eigen::Index>(k));
  return stats;
}

FlowPrediction predict_refined(nn::FlowNet3D& model, const core::FramePair& pair, const InferenceOptions& options,
                               const RefineOptions& refine) {
  FlowPrediction p = uses_test_time(refine.method) ? predict_flow_test_time(model, pair, options, refine.tto)
                                                   : predict_flow(model, pair, options);
  refine_prediction(pair, p, options.ground, refine);
  return p;
}

}  // namespace sceneflow::infer
