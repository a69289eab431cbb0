#pragma once
/// Sensor poses of a sequence in the KITTI odometry layout (poses.txt): one line per sweep, twelve numbers
/// r11 r12 r13 tx r21 r22 r23 ty r31 r32 r33 tz, the world-from-sensor pose [R t] of that sweep.

#include <string>
#include <vector>

#include <Eigen/Core>

namespace sceneflow::io {

/// Reads a poses file. Throws core::FileError naming the file and line for a line without exactly twelve
/// finite numbers or with a rotation block that is not a rotation (within 1e-3).
std::vector<Eigen::Matrix4d> read_poses(const std::string& path);

/// Writes a poses file atomically (full double precision). Throws core::FileError on I/O failure.
void write_poses(const std::string& path, const std::vector<Eigen::Matrix4d>& poses);

/// The ego motion between sweeps i and j of a sequence with world-from-sensor poses: pose_j⁻¹·pose_i, which
/// maps sensor-i coordinates to sensor-j ones (core::FramePair::ego_motion).
Eigen::Matrix4d relative_motion(const Eigen::Matrix4d& pose_i, const Eigen::Matrix4d& pose_j);

}  // namespace sceneflow::io
