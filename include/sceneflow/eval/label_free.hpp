#pragma once
/// Label-free quality measures of a flow, for real sequences without ground truth (most real data).
///
/// (a) Distance to the next sweep: for each scored frame-1 point p with flow f, the distance from p + f to the
///     nearest non-ground point of frame 2, capped at `cap` (a point whose surface frame 2 did not see would
///     otherwise dominate). This is the paper's nearest-neighbour loss used as a metric. It rewards flow that
///     lands on frame 2's surfaces; it is fooled by flow that lands on *some* surface: any non-rigid flow that
///     drags points onto the nearest wall lowers it while being wrong, and along a surface (a wall, a car's side)
///     it cannot see sliding at all.
/// (b) Cycle consistency: the method also run backwards (frame 2 to frame 1, the reversed pair); for p + f, the
///     backward flow b of its nearest non-ground frame-2 point brings it back, and ||p + f + b − p|| (capped)
///     measures how far forward and backward disagree. It rewards self-consistent flow; it is fooled by
///     methods that are consistently wrong (zero flow scores 0 on a static scene and on a moving one alike).
/// (c) Static consistency: on the points that a sequence-level odometry calls static (its motion T brings them
///     within `static_distance` of frame 2's non-ground points), ||f − (T·p − p)||, capped. It rewards leaving
///     the static world at the sensor's motion; it is fooled by the odometry itself (its own flow scores 0 by
///     construction) and says nothing of moving objects, so it is read beside (a).
/// All are reported per range band (horizontal distance from the sensor), point-weighted over a sequence, and
/// compared between methods on the same points: each measure alone can be gamed, and only differences between
/// methods on the same pairs mean something.

#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <vector>

#include "sceneflow/core/point_cloud.hpp"
#include "sceneflow/registration/point_index.hpp"
#include "sceneflow/registration/rigid_motion.hpp"

namespace sceneflow::eval {

struct LabelFreeOptions {
  float cap = 1.0f;  ///< m
  float static_distance = 0.1f;  ///< m: (c)'s static points land this near frame 2 under the odometry
  /// Band k holds horizontal ranges [edges[k], edges[k+1]) m; the last band is open above the last edge.
  std::vector<float> range_edges = {0.0f, 10.0f, 20.0f, 35.0f};
};

struct DistanceSums {
  std::int64_t count = 0;
  double sum = 0;  ///< m, each term capped
  double mean() const;  ///< NaN when empty
};

struct LabelFreeSums {
  std::vector<DistanceSums> next_sweep;  ///< (a) per band
  std::vector<DistanceSums> cycle;       ///< (b) per band; empty when the method was not run backwards
  std::vector<DistanceSums> static_consistency;  ///< (c) per band; empty without an odometry

  void add(const LabelFreeSums& other);
  DistanceSums next_sweep_total() const;
  DistanceSums cycle_total() const;
  DistanceSums static_total() const;
  nlohmann::json to_json(const LabelFreeOptions& options) const;
};

/// The pair run backwards: frame 2 as frame 1 and frame 1 as frame 2, with the labels swapped likewise, the
/// inverse ego motion, and no flow or estimates (they do not reverse).
core::FramePair reversed_pair(const core::FramePair& pair);

/// The measures of one pair. `flow` [N1,3] is the method's flow of pair.pos1, `scored` [N1] flags the points to
/// score (non-ground, predicted); `next` indexes frame 2's non-ground points. `backward`, when given, is the
/// method's flow of those same indexed points run backwards (one row per point of `next`, in its order);
/// `odometry`, when given, is the sequence odometry's motion of the pair (frame-1 to frame-2 coordinates).
LabelFreeSums label_free_sums(const core::Points& pos1, const core::Points& flow, const std::vector<std::uint8_t>& scored,
                              const registration::PointIndex& next, const core::Points* backward,
                              const registration::RigidMotion* odometry, const LabelFreeOptions& options = {});

}  // namespace sceneflow::eval
