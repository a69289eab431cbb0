// KITTI logs and plain sweep folders from arbitrary index files: the input is a mode byte and then the text
// files of the log, separated by kPartSeparator, written beside two or three fixed valid velodyne sweeps.
//   mode & 3 == 0 or 3: odometry sequence  seq/04/{poses.txt, calib.txt, times.txt}, seq/04/velodyne/*.bin
//                       (bit 4: poses.txt goes to poses/04.txt, the devkit's place, instead)
//   mode & 3 == 1:      raw drive  seq/04/velodyne_points/{timestamps.txt, data/*.bin}, calib_imu_to_velo.txt,
//                       oxts/data/*.txt (parts: timestamps, calib, oxts 0, 1, 2; bit 4: calib one folder up)
//   mode & 3 == 2:      plain sweeps (--format sweeps)  seq/04/{poses.txt, times.txt, *.bin}
// Bit 2: three sweeps instead of two; bit 3: drop_non_finite. read_poses also reads every poses file directly.

#include <array>
#include <cstdint>
#include <string>

#include "log_fuzz_support.hpp"
#include "sceneflow/io/poses.hpp"

namespace {

namespace io = sceneflow::io;
namespace fz = sceneflow::fuzz;

// A valid KITTI .bin sweep (x y z intensity float32 per point), 4 points, different per index.
std::string sweep_bytes(int index) {
  std::array<float, 16> values{};
  for (int p = 0; p < 4; ++p) {
    values[static_cast<std::size_t>(4 * p + 0)] = 1.0f + static_cast<float>(p + index);
    values[static_cast<std::size_t>(4 * p + 1)] = -0.5f * static_cast<float>(p);
    values[static_cast<std::size_t>(4 * p + 2)] = 0.25f * static_cast<float>(index);
    values[static_cast<std::size_t>(4 * p + 3)] = 0.125f * static_cast<float>(p);
  }
  return std::string(reinterpret_cast<const char*>(values.data()), sizeof values);
}

void read_poses_directly(const fz::fs::path& path) {
  fz::attempt([&] {
    for (const Eigen::Matrix4d& pose : io::read_poses(path.string())) {
      fz::check(pose.allFinite(), "read_poses gives finite poses");
      fz::check(pose.row(3) == Eigen::RowVector4d(0, 0, 0, 1), "read_poses gives homogeneous poses");
    }
  });
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const unsigned mode = data[0];
  const unsigned kind = (mode & 3u) % 3u;
  const int num_sweeps = (mode & 4u) ? 3 : 2;
  io::ReadOptions options;
  options.drop_non_finite = (mode & 8u) != 0;
  const bool elsewhere = (mode & 16u) != 0;
  const std::string_view rest(reinterpret_cast<const char*>(data) + 1, size - 1);

  const fz::fs::path& root = fz::fresh_scratch_dir();
  const fz::fs::path log = root / "seq" / "04";
  auto part = [](const std::vector<std::string_view>& parts, std::size_t i, const fz::fs::path& path) {
    if (i < parts.size()) fz::put_file(path, parts[i]);
  };
  if (kind == 0) {
    const std::vector<std::string_view> parts = fz::split_parts(rest, 3);
    for (int i = 0; i < num_sweeps; ++i) fz::put_file(log / "velodyne" / ("00000" + std::to_string(i) + ".bin"), sweep_bytes(i));
    const fz::fs::path poses = elsewhere ? root / "poses" / "04.txt" : log / "poses.txt";
    part(parts, 0, poses);
    part(parts, 1, log / "calib.txt");
    part(parts, 2, log / "times.txt");
    if (!parts.empty()) read_poses_directly(poses);
  } else if (kind == 1) {
    const std::vector<std::string_view> parts = fz::split_parts(rest, 5);
    for (int i = 0; i < num_sweeps; ++i) {
      fz::put_file(log / "velodyne_points" / "data" / ("000000000" + std::to_string(i) + ".bin"), sweep_bytes(i));
    }
    part(parts, 0, log / "velodyne_points" / "timestamps.txt");
    part(parts, 1, (elsewhere ? log.parent_path() : log) / "calib_imu_to_velo.txt");
    for (std::size_t i = 2; i < parts.size(); ++i) {
      part(parts, i, log / "oxts" / "data" / ("000000000" + std::to_string(i - 2) + ".txt"));
    }
  } else {
    const std::vector<std::string_view> parts = fz::split_parts(rest, 2);
    for (int i = 0; i < num_sweeps; ++i) fz::put_file(log / ("00000" + std::to_string(i) + ".bin"), sweep_bytes(i));
    part(parts, 0, log / "poses.txt");
    part(parts, 1, log / "times.txt");
    read_poses_directly(log / "poses.txt");
  }
  fz::read_whole_log(log.string(), kind == 2 ? io::LogFormat::kSweeps : io::LogFormat::kKitti, options);
  return 0;
}
