#pragma once
/// Three-way EPE, the metric of the 2023 Argoverse 2 scene-flow challenge ("EPE 3-Way Average").
///
/// Scored points: the non-ground frame-1 points a method predicted with |x| <= range and |y| <= range in the
/// frame-1 sensor frame (50 m; the "close" subset: 35 m). Each is
///   dynamic     when ||flow* − ego flow|| >= dynamic_speed · dt (0.5 m/s; dt from the pair, else 0.1 s),
///               the ego flow coming from the pair's poses, else from the rigid motion most of the ground-truth
///               flow follows (fitted_ego_motion);
///   foreground  when its "foreground" label is non-zero, or without one, when its "class" label is a movable
///               object class of the simulator (car, van, cyclist, pedestrian, flying object).
/// Three-way EPE = (EPE foreground-dynamic + EPE foreground-static + EPE background-static) / 3, each a
/// point-weighted mean over the whole split; background-dynamic points are counted but not part of it. A
/// category with no point in the whole split is left out of the mean (and the JSON says which are empty).

#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <vector>

#include "sceneflow/core/point_cloud.hpp"
#include "sceneflow/metrics/flow_metrics.hpp"

namespace sceneflow::eval {

struct ThreeWayOptions {
  float range = 50.0f;          ///< m, |x| and |y| in the frame-1 sensor frame
  float close_range = 35.0f;    ///< m, the "close" subset
  float dynamic_speed = 0.5f;   ///< m/s of motion of its own that makes a point dynamic
  double default_dt = 0.1;      ///< s, for pairs that do not store their time step
  float fit_threshold = 0.05f;  ///< m, inlier distance of the ego motion fitted to the flow without poses
};

/// The four categories of one range.
struct ThreeWaySums {
  metrics::FlowErrorSums foreground_dynamic, foreground_static, background_static, background_dynamic;

  void add(const ThreeWaySums& other);
  /// Mean of the EPEs of the three scored categories that hold points; NaN when none does.
  double epe() const;
  nlohmann::json to_json() const;
};

/// Both ranges of one scene or of a whole split.
struct ThreeWayResult {
  ThreeWaySums full;   ///< within `range`
  ThreeWaySums close;  ///< within `close_range`

  void add(const ThreeWayResult& other);
  nlohmann::json to_json() const;
};

/// Per point of frame 1: 1 when foreground ("foreground" label, else a movable "class"); empty when the pair has
/// neither label, so that no three-way split is possible.
std::vector<std::uint8_t> foreground_points(const core::FramePair& pair);

/// The three-way sums of one scene for the predicted `flow` of the points flagged in `scored` (non-ground and
/// predicted). Empty when the pair has no ground-truth flow or no foreground labels.
std::optional<ThreeWayResult> three_way_sums(const core::FramePair& pair, const core::Points& flow,
                                             const std::vector<std::uint8_t>& scored,
                                             const ThreeWayOptions& options = {});

}  // namespace sceneflow::eval
