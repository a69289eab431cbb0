#pragma once
/// Ego motion as a stage of the pipeline. T maps frame-1 sensor coordinates to frame-2 ones (a static point p of
/// frame 1 is at T·p in frame 2). Compensation maps frame 2 into frame 1, and the network's target becomes the
/// residual flow:
///
///   compensated frame 2   pos2' = T⁻¹·pos2
///   residual              r     = T⁻¹·(pos1 + flow) − pos1
///   full flow             flow  = T·(pos1 + r) − pos1 = (T·pos1 − pos1) + R·r      (R the rotation of T)
///
/// Static points have r = 0 exactly when T is the true ego motion; moving points keep their own motion.

#include <optional>
#include <string>

#include "sceneflow/core/point_cloud.hpp"
#include "sceneflow/registration/fit_quality.hpp"
#include "sceneflow/registration/icp.hpp"
#include "sceneflow/registration/rigid_motion.hpp"
#include "sceneflow/registration/translation_search.hpp"

namespace sceneflow::registration {

/// Where the ego motion comes from.
enum class EgoMotion {
  kNone,   ///< no compensation: the network predicts the full flow (the paper's setting)
  kIcp,    ///< ICP of the non-ground frame-1 points onto the non-ground frame-2 points
  kPoses,  ///< the sensor poses stored with the data (core::FramePair::ego_motion)
};

/// "none" | "icp" | "poses"; throws core::ConfigError naming `key`.
EgoMotion parse_ego_motion(const std::string& text, const std::string& key = "ego_motion");
std::string to_string(EgoMotion source);

struct EgoMotionOptions {
  EgoMotion source = EgoMotion::kNone;
  IcpOptions icp;
  /// kIcp: where ICP from the identity fits poorly (fit below), ICP again from the translation this search finds,
  /// and the better fit is kept (search.radius 0: no search).
  TranslationSearchOptions search;
  /// kIcp: the fit quality every estimate carries, and what counts as poor.
  FitQualityOptions fit;
};

/// An ego motion and, where it was registered (kIcp), how well it fits.
struct EgoMotionEstimate {
  RigidMotion motion;
  std::optional<RegistrationFit> fit;
  bool searched = false;  ///< ICP started from the translation search (its fit was the better one)
};

/// The ego motion of `pair` under `options`: the identity for kNone; for kIcp, ICP from `pos1` onto `pos2`
/// (the caller passes the points to register, normally the non-ground ones); for kPoses, pair.ego_motion.
/// Throws core::Error when kPoses is asked for and the pair carries no poses.
RigidMotion estimate_ego_motion(const core::FramePair& pair, const core::Points& pos1, const core::Points& pos2,
                                const EgoMotionOptions& options);

/// The same with its fit quality: for kIcp, ICP from the identity (on one point per options.icp.voxel_size voxel
/// of pos1 where that is set); where is_poor says that fit is poor and options.search.radius > 0, ICP again from
/// search_translation's answer, keeping the fit with more inliers. The fit is measured on the registered points.
EgoMotionEstimate estimate_ego_motion_fit(const core::FramePair& pair, const core::Points& pos1,
                                          const core::Points& pos2, const EgoMotionOptions& options);

/// The same onto `target`, an index over pos2 that the caller keeps for later stages (the clusters query the same
/// frame-2 points), instead of one built and dropped here.
EgoMotionEstimate estimate_ego_motion_fit(const core::FramePair& pair, const core::Points& pos1,
                                          const PointIndex& target, const EgoMotionOptions& options);

/// The pair with frame 2 mapped into frame 1 by T⁻¹ and its flow (if any) replaced by the residual; labels,
/// colours and dt are kept, and ego_motion becomes the identity (what is left to compensate).
core::FramePair compensate(const core::FramePair& pair, const RigidMotion& ego);

/// T·p − p for every row: the flow of static points under the ego motion T.
core::Points ego_flow(const core::Points& pos1, const RigidMotion& ego);

/// The full flow (T·pos1 − pos1) + R·r from the residual r [N,3] of the points pos1 [N,3].
core::Points compose_flow(const core::Points& pos1, const RigidMotion& ego, const core::Points& residual);

}  // namespace sceneflow::registration
