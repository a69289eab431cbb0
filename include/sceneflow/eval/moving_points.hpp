#pragma once
/// Which frame-1 points move on their own (rather than only appearing to move with the sensor), for the
/// moving/static split of the metrics: ego-motion-dominated averages hide the error on moving objects.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "sceneflow/core/point_cloud.hpp"
#include "sceneflow/registration/rigid_motion.hpp"

namespace sceneflow::eval {

/// How the split was obtained.
enum class MotionSource {
  kNone,         ///< no split possible (no flow)
  kLabels,       ///< the pair's "moving" labels (the simulator's: the point's object moves)
  kEgoResidual,  ///< ground-truth flow farther than the threshold from a robustly fitted ego motion
};
std::string to_string(MotionSource source);

struct MovingMask {
  std::vector<std::uint8_t> moving;  ///< [N1] 1 for moving points
  MotionSource source = MotionSource::kNone;
};

/// "moving" labels when the pair has them. Otherwise, with ground-truth flow: the rigid ego motion fitted to
/// pos1 -> pos1 + flow over the points not excluded by `exclude` (e.g. ground), refitted twice on the points
/// whose flow lies within `threshold` (m) of it; a point is moving when its flow differs from the ego flow by
/// more than `threshold`. Without flow or labels: source kNone and an empty mask.
/// The rigid motion that most of the points follow under the ground-truth flow: fitted (least squares) to
/// pos1 -> pos1 + flow over the points not excluded by `exclude`, refitted twice on the points whose flow lies
/// within `threshold` (m) of it. Empty without flow or with fewer than 3 points to fit.
std::optional<registration::RigidMotion> fitted_ego_motion(const core::FramePair& pair, float threshold = 0.05f,
                                                           const std::vector<std::uint8_t>* exclude = nullptr);

/// The sensor's motion the challenge metrics measure each point's own motion against: the pair's poses where it
/// has them (exact), else fitted_ego_motion over the points flagged in `scored`. Empty when neither is possible.
std::optional<registration::RigidMotion> scoring_ego_motion(const core::FramePair& pair,
                                                            const std::vector<std::uint8_t>& scored,
                                                            float fit_threshold = 0.05f);

MovingMask moving_points(const core::FramePair& pair, float threshold = 0.05f,
                         const std::vector<std::uint8_t>* exclude = nullptr);

/// Where each frame-1 point would be at frame 2 if it did not move on its own: ego·p. A rolling-shutter frame 1
/// that carries each point's firing time ("time_us" labels: microseconds from the sweep's time, which the
/// simulator writes) is deskewed first, each point moved by its share of the sensor motion ego implies over the
/// pair's dt, so that the static world's flow at the points' own times is taken out. Throws core::Error when
/// "time_us" is there without a positive dt.
core::Points static_positions(const core::FramePair& pair, const registration::RigidMotion& ego);

}  // namespace sceneflow::eval
