#pragma once
/// Euclidean clustering of a point cloud and the rigid-cluster refinement of a flow estimate: the non-ground
/// points of a LiDAR sweep fall apart into objects, each of which moves rigidly, so a noisy per-point flow can
/// be replaced, cluster by cluster, by one rigid motion: the motion fitted to the flow or, where it explains
/// the cluster much better, the motion ICP finds when it registers the cluster into frame 2 from that fit.

#include <cstdint>
#include <vector>

#include "sceneflow/core/point_cloud.hpp"
#include "sceneflow/registration/icp.hpp"
#include "sceneflow/registration/point_index.hpp"

namespace sceneflow::registration {

/// Connected components of the graph linking points at most `radius` apart (single linkage). Returns one
/// label per point: 0, 1, ... by decreasing component size (ties by lowest point index), or -1 for the points
/// of components smaller than `min_points`.
std::vector<std::int32_t> euclidean_clusters(const core::Points& points, double radius, std::int64_t min_points);

struct ClusterRefinementOptions {
  /// Linking distance of the clustering (m) and the smallest cluster that is refined. 1.25 m: chosen with
  /// icp_ratio (below) on two tuning sets, never on a test split (docs/experiments/refinement.md).
  double cluster_radius = 1.25;
  std::int64_t min_cluster_points = 10;
  /// ICP of each cluster into frame 2, started from the rigid fit of its flow.
  IcpOptions icp = {30, 1.0, 0.2, 0.8, 1e-5, IcpMetric::kPointToPoint};
  /// A cluster's motions are registered and scored on at most this many of its points, a fixed-seed random subset
  /// (subsample.hpp; 0: all of them); its every point then gets the chosen motion.
  std::int64_t max_registered_points = 0;
  /// A motion's score: the mean over the cluster of the distance from each moved point to its nearest
  /// frame-2 point, capped at this value (m), so that points with no counterpart (occlusion) do not decide.
  double score_cap = 0.5;
  /// ICP's motion replaces the fit only where its score is at most this fraction of the fit's. 0.6 with a
  /// 1.25 m cluster radius gave the lowest mean three-way EPE over the first 20 scenes of a kitti-like train split
  /// and a nuscenes-like tuning split (seed 12, 20 pairs), from ratios 0.3–1 and radii 0.3–1.5 m
  /// (docs/experiments/refinement.md; 0.3 with 0.5 m was the choice before the frame-2 hypotheses, on the kitti-like split
  /// alone).
  double icp_ratio = 0.6;
  /// Motions beyond ICP's reach: the frame-2 clusters of similar size (half to twice the points) whose centroid
  /// lies within `search_radius` (m) of the cluster's centroid under the default motion each give a
  /// translation to start one more ICP from; the `max_hypotheses` nearest are tried (0: none), and the ICP
  /// result of lowest score competes as above. 2 m: 0 (off), 1.5, 2, 2.5, 3 and 5 m tried on the first 20 scenes of
  /// a kitti-like train split (dt 0.1 s); 1.5 and 2 m tie, larger radii let static clusters jump to neighbours.
  double search_radius = 2.0;
  std::int64_t max_hypotheses = 3;
  /// With an ego motion: a cluster whose estimated flow departs from the ego motion's by less than this on
  /// average (m) keeps the ego motion, and no motion is searched for it (0: every cluster is searched). The
  /// scores above cannot tell a parked car, which ICP slides along the sampling pattern, from a slow one; an
  /// estimate that has learned which points move (a network with a motion gate, whose residual is near zero on
  /// static points) can, and this lets it decide which clusters the search may move.
  double min_estimated_motion = 0.0;
  /// With an ego motion: a cluster wider than this (m, the diagonal of its horizontal bounding box) keeps the
  /// ego motion, and no motion is searched for it (0: no limit). What moves on a road is at most a bus or a
  /// lorry long; walls, fences and rows of parked cars linked into one cluster are longer, and ICP can slide them
  /// along the sampling pattern by as much as the sensor moved.
  double max_extent = 0.0;
  /// With an ego motion: a cluster the ego motion already explains, its capped mean distance to frame 2 (the
  /// score below, on the registered points) at most this (m), keeps the ego motion, and no motion is searched for
  /// it (0: every cluster is searched). Static structure is most of a sweep and most of the search's time; a
  /// moving object leaves the ego motion far from frame 2.
  double static_score = 0.0;
  /// With an ego motion: a motion other than the ego motion is kept only where the cluster's surfaces pin it
  /// down, i.e. the mean of (n·d)² over the cluster's surface normals n (PCA of `icp.normal_neighbours` points),
  /// d the direction of the cluster's mean departure from the ego motion, is at least this (0: no test). A flat
  /// side seen along its length (a parked car beside the sensor, a wall) does not constrain a slide along it, and
  /// since the sampling of a sweep moves with the sensor, ICP slides it that way.
  double min_constraint = 0.0;
  /// Touching objects: a cluster whose chosen motion leaves at least `split_fraction` of its points farther than
  /// `split_distance` (m) from frame 2 is clustered again at half the linking distance and each part refined on
  /// its own; the parts' motions are kept where they depart from the cluster's by more than `split_gain` (m) on
  /// average over its points, else the cluster keeps its one motion. Up to `split_depth` times (0: never). A car
  /// driving past a parked one or along a wall is linked to it at 1.25 m, and one motion explains neither; seen
  /// side-on, the moving car's sides still lie on frame 2's, so only its ends (a tenth of the cluster) are far.
  /// Off by default: at depth 2 it cut the label-free distance on the held-out real KITTI drive (0.0719 →
  /// 0.0690 m) and the bucketed normalized EPE on the kitti-like test (0.325 → 0.284), but raised that split's
  /// EPE3D (0.0197 → 0.0221: parts of static structure get motions of their own) and changed nothing on the
  /// real Argoverse 2 pair (docs/results.md).
  int split_depth = 0;
  double split_fraction = 0.1;
  double split_distance = 0.3;
  double split_gain = 0.1;
  /// Non-rigid objects (a walking person's legs and arms): a cluster that gets a motion of its own and is at
  /// most this wide (m, the diagonal of its horizontal bounding box; 0: never) keeps, on top of that rigid
  /// motion, each point's own pull towards frame 2: the offset from its rigidly moved position to frame 2's
  /// nearest point where that is within `nonrigid_distance` (m), averaged over the cluster's points within
  /// `nonrigid_smoothing` (m) of it, so that the sampling's offsets average out and a limb's swing stays.
  double nonrigid_extent = 0.0;
  double nonrigid_distance = 0.3;
  double nonrigid_smoothing = 0.25;
};

struct ClusterRefinementStats {
  std::int64_t clusters = 0;           ///< clusters refined
  std::int64_t icp_chosen = 0;         ///< of which ICP's motion explained the cluster better than the fit
  std::int64_t ego_kept = 0;           ///< of which kept the ego motion (only with one)
  std::int64_t still_by_estimate = 0;  ///< of those, by min_estimated_motion, without a search
  std::int64_t still_by_extent = 0;    ///< of those, wider than max_extent, without a search
  std::int64_t still_by_score = 0;     ///< of those, explained by the ego motion within static_score, unsearched
  std::int64_t unconstrained = 0;      ///< of those, whose searched motion min_constraint rejected
  std::int64_t hypothesis_chosen = 0;  ///< of the ICP ones, started from a frame-2 cluster's centroid
  std::int64_t points_refined = 0;     ///< points in refined clusters
  std::int64_t split = 0;              ///< clusters split into parts (split_depth)
  std::int64_t nonrigid = 0;           ///< clusters that kept their points' own pulls (nonrigid_extent)

  ClusterRefinementStats& operator+=(const ClusterRefinementStats& o);
};

/// A frame's clusters at the refinement's linkage, as the refinement makes them from the frame alone. In a
/// sequence each sweep is frame 2 of one pair and frame 1 of the next, so a caller that keeps them (and frame 2's
/// kd-tree, ClusterFrames) computes them once per sweep instead of twice.
struct FrameClusters {
  std::vector<std::int32_t> labels;  ///< euclidean_clusters(points, cluster_radius, max(3, min_cluster_points))
  double radius = 0;                 ///< the linkage and smallest cluster they were made with
  std::int64_t min_points = 0;
};

/// The clusters of `points` [N,3] as refine_flow_by_clusters makes them under `options`.
FrameClusters cluster_frame(const core::Points& points, const ClusterRefinementOptions& options);

/// Precomputed parts for refine_flow_by_clusters; each one absent (null) is computed there. They must be of the
/// very pos1 and pos2 it is given: a size or linkage that does not match throws core::Error.
struct ClusterFrames {
  const FrameClusters* clusters1 = nullptr;  ///< of pos1
  const FrameClusters* clusters2 = nullptr;  ///< of pos2 (used for the search's hypotheses)
  const PointIndex* index2 = nullptr;        ///< over pos2
};

/// The refined flow of `pos1` [N,3] (non-ground frame-1 points) given its flow estimate `flow` [N,3] and
/// `pos2` [M,3] (non-ground frame-2 points): every point of a cluster gets the cluster's rigid motion, points
/// outside clusters keep their flow. With an `ego_motion` (the sensor's motion the estimate was made under),
/// that motion is each cluster's default, and the better of the fit and ICP replaces it only where it cuts the
/// score to at most icp_ratio of the ego motion's: static structure then keeps the ego motion exactly, whatever
/// noise the estimate had there. ICP starts from the fit and from the centroids of nearby frame-2 clusters
/// (search_radius), so that objects moving farther than ICP's correspondence distance are found; clusters the
/// estimate leaves within min_estimated_motion of the ego motion keep it without a search. `informed` [N] (1 where
/// the estimate speaks for the point; absent: everywhere) limits that rule to clusters at least half informed:
/// where a network saw only part of the sweep, the clusters it did not see are searched. Throws core::Error when
/// pos1, flow and `informed` differ in size. `frames` gives parts computed beforehand (the same results).
core::Points refine_flow_by_clusters(const core::Points& pos1, const core::Points& flow, const core::Points& pos2,
                                     const ClusterRefinementOptions& options = {},
                                     ClusterRefinementStats* stats = nullptr, const RigidMotion* ego_motion = nullptr,
                                     const std::vector<std::uint8_t>* informed = nullptr,
                                     const ClusterFrames* frames = nullptr);

/// [N] 1 for the points of `pos1` [N,3] in a cluster that refine_flow_by_clusters, given `ego_motion`, leaves at
/// the ego motion whatever the flow estimate says: one wider than max_extent, or one the ego motion explains within
/// static_score. A network need not be run on these points. `frames` as for refine_flow_by_clusters (clusters1,
/// index2). Throws core::ConfigError when static_score is not positive (no cluster is then explained).
std::vector<std::uint8_t> explained_by_motion(const core::Points& pos1, const core::Points& pos2,
                                              const RigidMotion& ego_motion, const ClusterRefinementOptions& options,
                                              const ClusterFrames* frames = nullptr);

}  // namespace sceneflow::registration
