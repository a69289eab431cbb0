#pragma once
/// LiDAR odometry over a sweep sequence, the way KISS-ICP does it (Vizzo et al., RA-L 2023): each sweep is
/// registered onto a local map of the sweeps before it rather than onto its predecessor alone.
///
///   prediction   the last relative motion again (constant velocity);
///   source       the sweep cropped to [min_range, max_range], one point per voxel of source_voxel·voxel_size;
///   registration robust point-to-plane ICP onto the map (icp.hpp) from the prediction, its correspondence limit
///                shrinking from 3σ to final_distance; σ is adaptive: the RMS of how far the prediction was off on
///                the sweeps so far that moved more than min_motion (KISS-ICP Eq. 7–8), initial_threshold before.
///                (KISS-ICP's point-to-point step crept along the walls of real KITTI sweeps and diverged within
///                50 sweeps of drive 0005; the point-to-plane ICP of the pairwise stage does not.)
///   map          a voxel hash (voxel_size) of up to max_points_per_voxel world points each, fed one point per
///                voxel of 0.5·voxel_size of each registered sweep, and cut to max_range around the sensor.
/// A wrong start beyond σ is not recovered; at 10 Hz the constant-velocity prediction is within centimetres.
/// Deskewing (a spinning sensor's sweep is not one instant) is deskew() below, driven by the same velocity.

#include <Eigen/Core>
#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <unordered_map>
#include <vector>

#include "sceneflow/core/point_cloud.hpp"
#include "sceneflow/registration/point_index.hpp"

namespace sceneflow::registration {

struct OdometryOptions {
  double voxel_size = 1.0;         ///< m, of the map's voxels (KISS-ICP: max_range / 100)
  double source_voxel = 1.5;       ///< the registered points: one per voxel of this many voxel_size
  double max_range = 100.0;        ///< m
  double min_range = 2.0;          ///< m: the sensor's own vehicle and mount
  int max_points_per_voxel = 20;
  double initial_threshold = 2.0;  ///< m, σ until enough motion has been seen
  double min_motion = 0.1;         ///< m: sweeps that moved less do not update σ
  int max_iterations = 50;
  double convergence = 1e-4;       ///< m: stop once an update moves no source point by more than this
  double final_distance = 0.3;     ///< m: the correspondence limit the registration ends at
  bool deskew = false;             ///< deskew each sweep by the predicted motion before registering it
};

/// The per-point time of a spinning sensor's sweep, as a fraction in [0, 1) of the sweep, from each point's
/// azimuth: the sweep starts and ends behind the sensor (-x) and turns clockwise seen from above (behind, left,
/// front, right), as KITTI's HDL-64E does; for sweeps without timestamps.
std::vector<double> azimuth_times(const core::Points& points);

/// The sweep as it would be seen at mid-sweep: point i, taken at `times[i]` ∈ [0, 1) of the sweep, moved by the
/// fraction (times[i] − 0.5) of the sensor's motion over one sweep. `motion` [4x4] is that motion as the pose of
/// the sensor at the end of the sweep in its frame at the start (pose_start⁻¹·pose_end); a fraction s of it turns
/// by s of its rotation angle about its axis and moves by s of its translation.
core::Points deskew(const core::Points& points, const std::vector<double>& times, const Eigen::Matrix4d& motion);

/// What one registration did, for its fit quality.
struct OdometryStep {
  Eigen::Matrix4d pose = Eigen::Matrix4d::Identity();  ///< world-from-sensor of the sweep (the first is the world)
  double sigma = 0;                                     ///< m, the adaptive threshold it was registered under
  std::int64_t correspondences = 0;                     ///< source points within final_distance of the map
  std::int64_t source_points = 0;
};

class Odometry {
 public:
  explicit Odometry(OdometryOptions options = {});
  ~Odometry();
  Odometry(Odometry&&) noexcept;
  Odometry& operator=(Odometry&&) noexcept;

  /// Registers the next sweep of the sequence ([N,3], its sensor frame; the first sweep defines the world) and
  /// adds it to the map. With options.deskew, the sweep is deskewed first (azimuth_times, the predicted motion)
  /// and the map holds the deskewed points. The same as accept(locate(sweep)).
  OdometryStep register_sweep(const core::Points& sweep);

  /// A sweep registered but not yet added: its step and what accept() adds to the state.
  struct Located {
    OdometryStep step;
    std::vector<Eigen::Vector3d> world;  ///< the sweep's map points (one per voxel of 0.5·voxel_size), world frame
    std::optional<double> deviation2;    ///< its squared prediction error, where it moved enough to count
  };
  /// The registration of the next sweep without changing the odometry (but for its map's kd-tree, built here
  /// if index_map() has not built it): a caller can register a sweep beside other work and add it only once the
  /// sweep turns out usable.
  Located locate(const core::Points& sweep);
  /// Adds a sweep located by locate() on the current state; returns its step.
  OdometryStep accept(Located located);
  /// Builds the map's kd-tree for the next locate() now (it is built there otherwise), so that a caller can
  /// build it beside other work. Not to be called at the same time as locate() or accept().
  void index_map();

  /// The poses so far, one per registered sweep.
  const std::vector<Eigen::Matrix4d>& poses() const { return poses_; }
  /// The map's points (world frame).
  core::Points map_points() const;

 private:
  struct VoxelMap;
  OdometryOptions options_;
  std::vector<Eigen::Matrix4d> poses_;
  std::vector<double> deviations2_;  // squared prediction errors of the sweeps that moved
  std::unique_ptr<VoxelMap> map_;
  std::unique_ptr<PointIndex> map_index_;  // over map_points(); null once the map has changed
};

}  // namespace sceneflow::registration
