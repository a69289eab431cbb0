// `sceneflow info`: what a file or folder holds, without changing anything.

#include <fmt/core.h>

#include <filesystem>
#include <string>
#include <vector>

#include "commands.hpp"
#include "sceneflow/core/error.hpp"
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

}  // namespace

void add_info_command(CLI::App& app, const GlobalOptions& /*global*/) {
  auto* cmd = app.add_subcommand("info", "Describe point-cloud files, pair files and sweep folders");
  auto paths = std::make_shared<std::vector<std::string>>();
  cmd->add_option("paths", *paths, "Files (.npz .npy .bin .pcd.bin .ply .pcd) or folders of sweeps")->required();
  cmd->callback([paths] {
    for (const auto& path : *paths) describe(path);
  });
}

}  // namespace sceneflow::cli
