#pragma once
/// Bucketed normalized EPE, the ranking metric of the 2024 Argoverse 2 scene-flow challenge ("I Can't Believe
/// It's Not Scene Flow!", Khatri et al., ECCV 2024).
///
/// Scored points: the non-ground frame-1 points a method predicted (the `scored` mask) with |x| < 35 m and
/// |y| < 35 m in the frame-1 sensor frame and a meta-class (categories.hpp). Each point's speed is the length of
/// its own motion, ||flow* − ego flow||, in metres per 0.1 s (a pair's flow is scaled by 0.1 s / dt); its error
/// ||flow − flow*|| is scaled alike. Speeds fall into the buckets [0, 0.04), [0.04, 0.08), ..., [1.96, 2.0) and
/// [2.0, ∞). Per meta-class, with the means taken point-weighted over the whole split:
///   static EPE          = mean error in the first bucket (metres per 0.1 s);
///   dynamic normalized  = the mean over the other buckets that hold points of (mean error / mean speed).
/// Zero flow beyond the ego motion scores exactly 1 on every dynamic bucket; perfect flow scores 0.
/// The headline is the mean of the dynamic normalized EPE over the four foreground meta-classes that hold
/// dynamic points (BACKGROUND has its static EPE only). A per-class three-way split (dynamic at >= 0.05 m per
/// 0.1 s, as in three_way.hpp) comes with it.

#include <array>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <vector>

#include "sceneflow/core/point_cloud.hpp"
#include "sceneflow/eval/categories.hpp"

namespace sceneflow::eval {

struct BucketedOptions {
  float range = 35.0f;           ///< m, |x| and |y| < range in the frame-1 sensor frame
  double bucket_width = 0.04;    ///< m per 0.1 s
  double max_speed = 2.0;        ///< m per 0.1 s: beyond it one open bucket
  double dynamic_speed = 0.05;   ///< m per 0.1 s: the per-class three-way split's dynamic threshold
  double default_dt = 0.1;       ///< s, for pairs that do not store their time step
  float fit_threshold = 0.05f;   ///< m, inlier distance of the ego motion fitted to the flow without poses

  /// Edges of the buckets: 0, width, ..., max_speed (the last bucket is open above max_speed).
  std::vector<double> edges() const;
};

/// Point-weighted sums of one (meta-class, speed bucket) cell.
struct BucketCell {
  std::int64_t count = 0;
  double error_sum = 0;  ///< m per 0.1 s
  double speed_sum = 0;  ///< m per 0.1 s
};

/// Sums of a scene or a split; every metric follows from them.
struct BucketedSums {
  /// [meta-class][bucket]: bucket 0 is static, the last one open.
  std::array<std::vector<BucketCell>, kMetaClassCount> cells;
  /// [meta-class][0 static, 1 dynamic]: per-class three-way sums (error in m per 0.1 s).
  std::array<std::array<BucketCell, 2>, kMetaClassCount> three_way{};

  explicit BucketedSums(std::size_t buckets = 0);
  void add(const BucketedSums& other);

  /// NaN when the class has no static point.
  double static_epe(MetaClass c) const;
  /// NaN when the class has no dynamic point.
  double dynamic_normalized(MetaClass c) const;
  /// Mean of dynamic_normalized over CAR, OTHER_VEHICLES, PEDESTRIAN and WHEELED_VRU where not NaN; NaN if none.
  double mean_dynamic() const;
  /// Mean of static_epe over the five classes where not NaN (the reference implementation's "static" average).
  double mean_static() const;
  /// Points of a class: all, and dynamic ones (speed >= the first edge above 0).
  std::int64_t points(MetaClass c) const;
  std::int64_t dynamic_points(MetaClass c) const;
  /// EPE of the class's points below / at or above dynamic_speed (NaN when empty).
  double three_way_epe(MetaClass c, bool dynamic) const;

  nlohmann::json to_json() const;
};

/// The sums of one scene for the predicted `flow` of the points flagged in `scored`. Empty when the pair has no
/// ground-truth flow, no per-point classes (meta_classes) or no ego motion to measure speeds against.
std::optional<BucketedSums> bucketed_sums(const core::FramePair& pair, const core::Points& flow,
                                          const std::vector<std::uint8_t>& scored, const BucketedOptions& options = {});

}  // namespace sceneflow::eval
