// `sceneflow info`: what a file or folder holds, without changing anything.

#include <fmt/core.h>

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include "commands.hpp"
#include "sceneflow/core/error.hpp"
#include "sceneflow/eval/sweep_statistics.hpp"
#include "sceneflow/io/cloud_file.hpp"
#include "sceneflow/io/npy.hpp"
#include "sceneflow/io/npz.hpp"
#include "sceneflow/io/pair_file.hpp"
#include "sceneflow/io/sequence.hpp"

namespace sceneflow::cli {

namespace {

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

std::string shape_text(const std::vector<std::int64_t>& shape) {
  std::string out = "[";
  for (std::size_t i = 0; i < shape.size(); ++i) out += (i ? "," : "") + std::to_string(shape[i]);
  return out + "]";
}

void print_bounds(const core::Points& xyz) {
  if (xyz.rows() == 0) return;
  const auto lo = xyz.colwise().minCoeff();
  const auto hi = xyz.colwise().maxCoeff();
  fmt::print("  bounds: x [{:.2f}, {:.2f}]  y [{:.2f}, {:.2f}]  z [{:.2f}, {:.2f}] m\n", lo(0), hi(0), lo(1), hi(1),
             lo(2), hi(2));
}

void describe_npz(const std::string& path) {
  const io::NpzArchive archive = io::read_npz(path);
  fmt::print("{}: npz with {} arrays\n", path, archive.size());
  for (const auto& [name, array] : archive) {
    fmt::print("  {:<14} {:<8} {}\n", name, io::dtype_name(array.dtype), shape_text(array.shape));
  }
  const bool is_pair = (archive.count("pos1") && archive.count("pos2")) ||
                       (archive.count("points1") && archive.count("points2"));
  if (!is_pair) return;
  const core::FramePair pair = io::pair_from_npz(archive, path);
  fmt::print("  pair: {} points at t, {} at t+1, {}\n", pair.pos1.rows(), pair.pos2.rows(),
             pair.flow ? "labeled" : "unlabeled");
  if (pair.flow && pair.flow->rows() > 0) {
    const Eigen::VectorXf magnitude = pair.flow->rowwise().norm();
    fmt::print("  flow magnitude: mean {:.3f} m, max {:.3f} m\n", magnitude.mean(), magnitude.maxCoeff());
  }
  print_bounds(pair.pos1);
}

void describe_cloud(const std::string& path) {
  const core::PointCloud cloud = io::read_cloud(path);
  std::string fields;
  for (const auto& [name, values] : cloud.fields) fields += (fields.empty() ? "" : ", ") + name;
  fmt::print("{}: {} points, fields: {}\n", path, cloud.size(), fields.empty() ? "none" : fields);
  print_bounds(cloud.xyz);
}

void describe(const std::string& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::is_directory(path, ec)) {
    const io::SweepSequence sequence(path);
    fmt::print("{}: sequence of {} sweeps ({} .. {})\n", path, sequence.size(),
               fs::path(sequence.paths().front()).filename().string(),
               fs::path(sequence.paths().back()).filename().string());
    return;
  }
  if (ends_with(path, ".npz")) return describe_npz(path);
  if (ends_with(path, ".npy")) {
    const io::NpyArray array = io::read_npy(path);
    fmt::print("{}: npy {} {}\n", path, io::dtype_name(array.dtype), shape_text(array.shape));
    return;
  }
  describe_cloud(path);
}

// --stats: the sweeps of `path` (a sweep, a pair file's frame 1, a folder of sweeps or of pair files), every
// `every`-th one, into one row of statistics.
eval::SweepStatistics sweep_statistics(const std::string& path, std::int64_t every) {
  namespace fs = std::filesystem;
  eval::SweepStatisticsAccumulator acc;
  const auto add = [&](const std::string& file, const core::Points& sweep) {
    try {
      acc.add(sweep);
    } catch (const core::FileError&) {
      throw;
    } catch (const core::Error& e) {
      throw core::FileError(file, e.what());
    }
  };
  std::error_code ec;
  if (!fs::is_directory(path, ec)) {
    add(path, ends_with(path, ".npz") || ends_with(path, ".npz.zst") ? io::read_pair(path).pos1
                                                                      : io::read_cloud(path).xyz);
    return acc.result();
  }
  std::vector<std::string> pairs;
  for (const auto& entry : fs::directory_iterator(path)) {
    const std::string name = entry.path().string();
    if (ends_with(name, ".npz") || ends_with(name, ".npz.zst")) pairs.push_back(name);
  }
  std::sort(pairs.begin(), pairs.end());
  if (!pairs.empty()) {
    for (std::size_t i = 0; i < pairs.size(); i += static_cast<std::size_t>(every)) add(pairs[i], io::read_pair(pairs[i]).pos1);
    return acc.result();
  }
  const io::SweepSequence sequence(path);
  for (std::int64_t i = 0; i < sequence.size(); i += every) add(sequence.paths()[static_cast<std::size_t>(i)], sequence.sweep(i).xyz);
  return acc.result();
}

void print_statistics(const std::vector<std::string>& paths, std::int64_t every) {
  fmt::print("{:<48} {:>6} {:>8} | {:>5} {:>5} {:>5} {:>5} {:>5} | {:>6} | {:>5} {:>5} {:>5} | {:>6} {:>6} {:>6}\n",
             "sweeps (share of points; spacing in m)", "sweeps", "points", "<10", "10-20", "20-35", "35-50", ">=50",
             "ground", ">0°", "0-10°", "<-10°", "nn<10", "nn<20", "nn<35");
  for (const std::string& path : paths) {
    const eval::SweepStatistics s = sweep_statistics(path, every);
    std::string name = path.size() > 48 ? "..." + path.substr(path.size() - 45) : path;
    fmt::print("{:<48} {:>6} {:>8.0f} | {:>5.3f} {:>5.3f} {:>5.3f} {:>5.3f} {:>5.3f} | {:>6.3f} | {:>5.3f} {:>5.3f} {:>5.3f} | "
               "{:>6.3f} {:>6.3f} {:>6.3f}\n",
               name, s.sweeps, s.points, s.range_share[0], s.range_share[1], s.range_share[2], s.range_share[3],
               s.range_share[4], s.ground_share, s.elevation_share[0], s.elevation_share[1], s.elevation_share[2],
               s.spacing_median[0], s.spacing_median[1], s.spacing_median[2]);
  }
}

}  // namespace

void add_info_command(CLI::App& app, const GlobalOptions& /*global*/) {
  auto* cmd = app.add_subcommand("info", "Describe point-cloud files, pair files and sweep folders");
  auto paths = std::make_shared<std::vector<std::string>>();
  cmd->add_option("paths", *paths,
                  "Files (.npz .npy .bin .pcd.bin .ply .pcd, each also zstd-compressed as .zst) or folders of sweeps")
      ->required();
  auto stats = std::make_shared<bool>(false);
  auto every = std::make_shared<std::int64_t>(1);
  cmd->add_flag("--stats", *stats,
                "One row of sweep statistics per path, to set simulated sweeps beside real ones: points per sweep, "
                "share by horizontal range, on the RANSAC ground and by elevation, and the median nearest-neighbour "
                "spacing of non-ground points by range (frame 1 of pair files)");
  cmd->add_option("--every", *every, "--stats: every K-th sweep or pair file of a folder")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->callback([paths, stats, every] {
    if (*stats) return print_statistics(*paths, *every);
    for (const auto& path : *paths) describe(path);
  });
}

}  // namespace sceneflow::cli
