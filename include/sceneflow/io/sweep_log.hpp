#pragma once
/// Driving logs as the datasets ship them: a time-ordered list of LiDAR sweeps with their sensor poses and
/// timestamps (and, for Argoverse 2, the annotated cuboids that give each pair its ground-truth flow).
///
/// Layouts read (LOG is the folder given):
/// - av2:      LOG/sensors/lidar/<timestamp_ns>.feather, LOG/city_SE3_egovehicle.feather (poses),
///             LOG/annotations.feather (cuboids with track ids; optional). Sweeps are in the ego frame.
/// - nuscenes: a dataroot with its table folder (v1.0-*/sample_data.json, ego_pose.json, calibrated_sensor.json,
///             sensor.json, sample.json, scene.json) and samples/ + sweeps/LIDAR_TOP/*.pcd.bin; one log per scene.
/// - kitti:    an odometry sequence (LOG/velodyne/*.bin, LOG/poses.txt or ../../poses/<seq>.txt, LOG/calib.txt,
///             LOG/times.txt) or a raw drive (LOG/velodyne_points/data/*.bin, velodyne_points/timestamps.txt,
///             LOG/oxts/data/*.txt, calib_imu_to_velo.txt here or one folder up).
/// - sweeps:   a plain folder of sweeps in any format read_cloud reads, with an optional poses.txt (KITTI pose
///             lines, world-from-sensor, one per sweep) and times.txt (seconds, one per sweep).

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "sceneflow/core/point_cloud.hpp"
#include "sceneflow/io/read_options.hpp"

namespace sceneflow::io {

enum class LogFormat { kAv2, kNuscenes, kKitti, kSweeps };

/// "av2", "nuscenes", "kitti" or "sweeps"; anything else throws core::Error naming `option`.
LogFormat parse_log_format(const std::string& name, const std::string& option);
std::string to_string(LogFormat format);

/// The log layout of `directory` (av2, nuscenes or kitti, recognised by the folders above), or nullopt when it is
/// none of them (a folder of pair files, or of plain sweeps, is nullopt: name `sweeps` to read the latter).
std::optional<LogFormat> detect_log_format(const std::string& directory);

/// The one-line description of the layouts read, for errors about unrecognised folders.
std::string log_layouts_help();

/// One sweep of a log.
struct LogSweep {
  std::string path;                   ///< the sweep file
  std::string name;                   ///< a short unique name (the file stem), used for output files
  std::optional<std::int64_t> timestamp_ns;  ///< acquisition time in nanoseconds, when known
  std::optional<Eigen::Matrix4d> pose;  ///< world-from-sensor pose, when known
};

/// The names of the scenes of a nuScenes dataroot, in the order of its scene table.
std::vector<std::string> nuscenes_scenes(const std::string& dataroot);

namespace detail {
struct LogAnnotations;  // per-format ground truth (Argoverse 2 cuboids)
}

class SweepLog {
 public:
  /// Reads the index of the log (file lists, poses, timestamps, annotations). `scene` picks one scene of a
  /// nuScenes dataroot (required there when it holds several; ignored by the other formats). Throws
  /// core::FileError naming the file for a missing or malformed part, and for a log with fewer than 2 sweeps.
  SweepLog(std::string directory, LogFormat format, ReadOptions options = {}, std::string scene = {});
  ~SweepLog();
  SweepLog(SweepLog&&) noexcept;
  SweepLog& operator=(SweepLog&&) noexcept;

  LogFormat format() const { return format_; }
  const std::string& directory() const { return directory_; }
  const std::vector<LogSweep>& sweeps() const { return sweeps_; }
  std::int64_t size() const { return static_cast<std::int64_t>(sweeps_.size()); }
  /// True when every sweep has a pose.
  bool has_poses() const;
  /// Things a user should know about how the log was read (a missing calibration, poses left out, ...).
  const std::vector<std::string>& notes() const { return notes_; }

  /// Reads sweep i in its sensor frame (fields as the format has them: intensity, ring, ...).
  core::PointCloud sweep(std::int64_t i) const;
  /// Pairs of consecutive sweeps: size() - 1.
  std::int64_t num_pairs() const { return size() - 1; }
  /// Pair i: sweep i as pos1, sweep i + 1 as pos2, the ego motion from the poses and Δt from the timestamps
  /// when known, and for annotated Argoverse 2 logs the ground-truth flow with labels "valid" (0 where the
  /// point's track is missing at t + 1), "foreground", "object_id" and, where the cuboids name their category,
  /// "av2_category" (av2_categories.hpp; -1 outside every cuboid, -2 for an unknown category).
  core::FramePair pair(std::int64_t i) const;

 private:
  std::string directory_;
  LogFormat format_;
  ReadOptions options_;
  std::vector<LogSweep> sweeps_;
  std::vector<std::string> notes_;
  std::unique_ptr<detail::LogAnnotations> annotations_;
};

}  // namespace sceneflow::io
