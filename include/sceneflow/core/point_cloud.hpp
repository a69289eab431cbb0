#pragma once
/// The two value types every module speaks: a point cloud and a frame pair.

#include <Eigen/Core>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace sceneflow::core {

/// [N,3] float32, row-major so that it maps onto a contiguous [N,3] tensor.
using Points = Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor>;

/// One sweep: positions plus optional per-point scalar fields
/// ("intensity", "ring", "time", ...), each of length N.
struct PointCloud {
  Points xyz;
  std::map<std::string, std::vector<float>> fields;

  std::int64_t size() const { return xyz.rows(); }
};

/// Two frames and what is known about their motion, in the KITTI scene-flow
/// convention: pos1 in the sensor frame at t, pos2 in the sensor frame at
/// t+dt, and pos1 + flow is where each surface point of frame 1 is at t+dt,
/// expressed in the t+dt sensor frame.
struct FramePair {
  Points pos1;                   ///< [N1,3]
  Points pos2;                   ///< [N2,3]
  std::optional<Points> flow;    ///< [N1,3] ground truth, when labeled
  std::optional<Points> color1;  ///< [N1,3] per-point features (0..1)
  std::optional<Points> color2;  ///< [N2,3]
  /// Per-point labels of frame 1, each of length N1: "ground", "object_id",
  /// "class", "occluded", "valid" (FlyingThings3D's valid_mask1), ...
  std::map<std::string, std::vector<std::int32_t>> labels;
  /// Per-point labels of frame 2, each of length N2 (e.g. "ground").
  std::map<std::string, std::vector<std::int32_t>> labels2;
  /// The ego motion T as a 4x4 homogeneous matrix, when the sensor poses are known: T maps frame-1 sensor
  /// coordinates to frame-2 sensor coordinates (T = pose2⁻¹·pose1 for world-from-sensor poses), so that a
  /// static point p of frame 1 is at T·p in frame 2.
  std::optional<Eigen::Matrix4d> ego_motion;
  /// Seconds between the two sweeps, when known.
  std::optional<double> dt;
  /// Flow estimates that another method stored with the pair (e.g. "est_flow" of the Argoverse 2 exports of
  /// ZeroFlow / ICP-Flow), each [N1,3], NaN on the rows it has no estimate for.
  std::map<std::string, Points> estimates;
};

/// Keeps the rows of `points` selected by `indices`, in that order.
Points select_rows(const Points& points, const std::vector<std::int64_t>& indices);

/// Keeps the points (and every field) selected by `indices`, in that order.
PointCloud select_points(const PointCloud& cloud, const std::vector<std::int64_t>& indices);

/// Keeps the frame-1 points (with flow, colour and labels) selected by
/// `indices1` and the frame-2 points selected by `indices2`.
FramePair select_points(const FramePair& pair, const std::vector<std::int64_t>& indices1,
                        const std::vector<std::int64_t>& indices2);

}  // namespace sceneflow::core
