#pragma once
/// Deskewing as a stage of the flow pipeline, for sweeps that are not motion-compensated (raw KITTI, or the
/// simulator's rolling-shutter sweeps). A spinning sensor measures each point at its own time within the sweep,
/// from where the sensor is then, so a moving sensor smears the static world across the sweep. The flow of such
/// a point is defined as for any point (sim/ground_truth.hpp): p + f is where its surface is at frame 2's time
/// (mid-sweep), in the sensor frame of that time.
///
///   times       each point's time in its sweep, a fraction in [0, 1) read off its azimuth
///               (registration::azimuth_times: the sweep starts and ends behind the sensor, 0.5 is straight ahead);
///   deskew      both frames moved to their mid-sweep instants by the sensor's motion, taken as constant over the
///               pair: the inverse of the pair's ego motion T, spread over `sweeps_per_pair` sweeps;
///   the flow    estimated by any pipeline between the deskewed frames (the ego motion T still holds: it relates
///               the two mid-sweep instants);
///   back        each raw point's flow is its deskewed position moved by that flow, less its raw position. The
///               motion beyond T (a moving object's own) was measured between the point's own time in sweep 1
///               and the same azimuth's time in sweep 2, both `sweeps_per_pair` sweeps apart; it is rescaled to
///               the time from the point's own instant to frame 2's mid-sweep, 1 + (0.5 − time) / sweeps_per_pair
///               times as long.

#include <optional>
#include <vector>

#include "sceneflow/core/point_cloud.hpp"
#include "sceneflow/data/transforms.hpp"
#include "sceneflow/infer/predict.hpp"
#include "sceneflow/registration/ego_motion.hpp"
#include "sceneflow/registration/rigid_motion.hpp"

namespace sceneflow::infer {

/// A pair moved to its frames' mid-sweep instants, with what it takes to bring a flow back.
struct DeskewedPair {
  core::FramePair pair;             ///< both frames deskewed; its flow labels (if any) re-based on them
  registration::RigidMotion ego;    ///< the ego motion T the frames were deskewed by
  double sweeps_per_pair = 1.0;
  std::vector<double> times1;       ///< [N1] frame 1's point times, fractions of a sweep
};

/// Sweeps between the pair's two frames: round(pair.dt · sweep_rate_hz), at least 1 (1 when dt is unknown).
double sweeps_per_pair(const core::FramePair& pair, double sweep_rate_hz);

/// Both frames of `pair` deskewed by the sensor motion the ego motion `ego` (frame-1 → frame-2 map) implies.
/// Throws core::Error when sweeps_per_pair < 1.
DeskewedPair deskew_pair(const core::FramePair& pair, const registration::RigidMotion& ego, double sweeps_per_pair);

/// The flow `p.flow`, predicted for `deskewed.pair`, made the flow of `raw`'s frame 1 as recorded (see above).
/// The masks of `p` index the same points and are kept; p.ego_motion is kept.
void undo_deskew(const core::FramePair& raw, const DeskewedPair& deskewed, FlowPrediction& p);

/// The ego motion to deskew by under `ego`'s source: the pair's poses (kPoses), ICP of the non-ground points of
/// the sweeps as recorded (kIcp; under a constant motion the raw sweeps are one rigid motion apart too), or none
/// (kNone: nothing tells the sensor's motion).
std::optional<registration::RigidMotion> deskew_motion(const core::FramePair& pair,
                                                       const data::GroundRemovalOptions& ground,
                                                       const registration::EgoMotionOptions& ego);

}  // namespace sceneflow::infer
