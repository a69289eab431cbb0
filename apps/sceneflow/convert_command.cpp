// `sceneflow convert`: read a sweep or a pair in any supported format,
// pre-process it (ground removal, cropping, subsampling, centring) and write it.

#include <fmt/core.h>

#include <algorithm>
#include <filesystem>
#include <iterator>
#include <random>
#include <string>
#include <vector>

#include "commands.hpp"
#include "sceneflow/core/error.hpp"
#include "sceneflow/data/transforms.hpp"
#include "sceneflow/io/cloud_file.hpp"
#include "sceneflow/io/flyingthings_npz.hpp"
#include "sceneflow/io/npz.hpp"
#include "sceneflow/io/pair_file.hpp"
#include "sceneflow/io/scene_flow_npz.hpp"

namespace sceneflow::cli {

namespace {

struct ConvertOptions {
  std::string input;
  std::string output;
  std::string ground = "none";
  float height_threshold = -1.4f;
  std::vector<float> range;  // min, max
  std::vector<float> box;    // xmin ymin zmin xmax ymax zmax
  std::int64_t subsample = 0;
  std::string sampling = "random";
  bool centre = false;
  bool drop_non_finite = false;
  std::uint64_t seed = 0;
  std::string layout = "kitti";
  std::string format;  // --format of a log folder
  std::string scene;   // --scene (nuScenes)
};

namespace fs = std::filesystem;

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

bool is_pair_file(const std::string& path) {
  if (!ends_with(path, ".npz")) return false;
  const io::NpzArchive archive = io::read_npz(path);
  return (archive.count("pos1") && archive.count("pos2")) || (archive.count("points1") && archive.count("points2"));
}

// Intersection of the selections every configured crop makes; in input order.
data::Indices cropped(const core::Points& points, const ConvertOptions& o) {
  data::Indices keep(static_cast<std::size_t>(points.rows()));
  for (std::size_t i = 0; i < keep.size(); ++i) keep[i] = static_cast<std::int64_t>(i);
  auto intersect = [&keep](const data::Indices& other) {
    data::Indices out;
    std::set_intersection(keep.begin(), keep.end(), other.begin(), other.end(), std::back_inserter(out));
    keep = std::move(out);
  };
  if (!o.range.empty()) intersect(data::within_range(points, o.range[0], o.range[1]));
  if (!o.box.empty()) {
    intersect(data::within_box(points, Eigen::Vector3f(o.box[0], o.box[1], o.box[2]),
                               Eigen::Vector3f(o.box[3], o.box[4], o.box[5])));
  }
  return keep;
}

data::Indices sampled(const core::Points& points, const ConvertOptions& o, std::mt19937_64& rng) {
  if (o.sampling == "fps") return data::farthest_point_subsample(points, o.subsample);
  return data::random_subsample(points.rows(), o.subsample, rng);
}

data::GroundRemovalOptions ground_options(const ConvertOptions& o) {
  data::GroundRemovalOptions g;
  g.method = data::parse_ground_removal(o.ground, "--ground");
  g.height_threshold = o.height_threshold;
  g.ransac.seed = o.seed;
  return g;
}

// Pre-processes a pair as the options say.
core::FramePair processed(core::FramePair input, const ConvertOptions& o) {
  core::FramePair pair = data::remove_ground(std::move(input), ground_options(o));
  pair = core::select_points(pair, cropped(pair.pos1, o), cropped(pair.pos2, o));
  if (o.subsample > 0) {
    std::mt19937_64 rng(o.seed);
    const data::Indices keep1 = sampled(pair.pos1, o, rng);
    const data::Indices keep2 = sampled(pair.pos2, o, rng);
    pair = core::select_points(pair, keep1, keep2);
  }
  if (o.centre) {
    const Eigen::Vector3f offset = -data::centroid(pair.pos1);
    data::translate(pair.pos1, offset);
    data::translate(pair.pos2, offset);
  }
  return pair;
}

void write_pair_file(const std::string& path, const core::FramePair& pair, const ConvertOptions& o) {
  if (o.layout == "flyingthings") {
    io::write_flyingthings(path, pair);
  } else {
    io::write_kitti_sceneflow(path, pair);
  }
}

void convert_pair(const ConvertOptions& o) {
  io::ReadOptions read;
  read.drop_non_finite = o.drop_non_finite;
  const core::FramePair pair = processed(io::read_pair(o.input, read), o);
  if (ends_with(o.output, ".npz")) {
    write_pair_file(o.output, pair, o);
    fmt::print("{}: {} + {} points\n", o.output, pair.pos1.rows(), pair.pos2.rows());
    return;
  }
  // A single-cloud format: frame 1, with the flow as fields when labeled.
  core::PointCloud cloud;
  cloud.xyz = pair.pos1;
  if (pair.flow) {
    const char* names[] = {"flow_x", "flow_y", "flow_z"};
    for (int c = 0; c < 3; ++c) {
      auto& field = cloud.fields[names[c]];
      field.resize(static_cast<std::size_t>(pair.flow->rows()));
      for (Eigen::Index i = 0; i < pair.flow->rows(); ++i) field[static_cast<std::size_t>(i)] = (*pair.flow)(i, c);
    }
  }
  io::write_cloud(o.output, cloud);
  fmt::print("{}: {} points (frame 1{})\n", o.output, cloud.size(), pair.flow ? " with flow" : "");
}

void convert_cloud(const ConvertOptions& o) {
  io::ReadOptions read;
  read.drop_non_finite = o.drop_non_finite;
  core::PointCloud cloud = data::remove_ground(io::read_cloud(o.input, read), ground_options(o));
  cloud = core::select_points(cloud, cropped(cloud.xyz, o));
  if (o.subsample > 0) {
    std::mt19937_64 rng(o.seed);
    cloud = core::select_points(cloud, sampled(cloud.xyz, o, rng));
  }
  if (o.centre) data::translate(cloud.xyz, -data::centroid(cloud.xyz));
  if (ends_with(o.output, ".npz") && is_pair_file(o.input)) {
    throw core::Error("--output: a pair can only be written from a pair file");
  }
  io::write_cloud(o.output, cloud);
  fmt::print("{}: {} points\n", o.output, cloud.size());
}

// A driving log: one pair file <sweep name>.npz per pair of consecutive sweeps in the output folder (a
// subfolder per scene of a nuScenes dataroot), with the ego motion, Δt and, where the log has them, the labels.
void convert_log(std::vector<NamedLog>& logs, const ConvertOptions& o, const GlobalOptions& global) {
  if (ends_with(o.output, ".npz")) throw CLI::ValidationError("output", "a log is written as a folder of pair files");
  std::int64_t total = 0, done = 0;
  for (const NamedLog& l : logs) total += l.log.num_pairs();
  ProgressDisplay progress("convert", global);
  for (NamedLog& l : logs) {
    const fs::path out = fs::path(o.output) / l.name;
    fs::create_directories(out);
    for (std::int64_t i = 0; i < l.log.num_pairs(); ++i) {
      const std::string& name = l.log.sweeps()[static_cast<std::size_t>(i)].name;
      write_pair_file((out / (name + ".npz")).string(), processed(l.log.pair(i), o), o);
      progress.update(++done, total);
    }
  }
  progress.finish();
  fmt::print("{}: {} pair files from {} log{}\n", o.output, total, logs.size(), logs.size() == 1 ? "" : "s");
}

}  // namespace

void add_convert_command(CLI::App& app, const GlobalOptions& global) {
  auto* cmd = app.add_subcommand(
      "convert",
      "Convert a sweep or a pair between formats, optionally removing ground, cropping, subsampling, centring");
  auto o = std::make_shared<ConvertOptions>();
  cmd->add_option("input", o->input,
                  "Sweep (.bin .pcd.bin .ply .pcd .npy .npz), pair file (.npz), or a driving log folder (written "
                  "as a folder of pair files, one per pair of consecutive sweeps)")
      ->required()
      ->check(CLI::ExistingPath);
  cmd->add_option("output", o->output,
                  "Output file; its extension picks the format. A pair written to .npz stays a pair; "
                  "to any other format, frame 1 is written with flow_x/y/z fields when labeled")
      ->required();
  add_ground_options(cmd, o->ground, o->height_threshold, "Ground removal");
  cmd->add_option("--range", o->range, "Keep points with horizontal range in [MIN,MAX] m")
      ->expected(2)
      ->delimiter(',');
  cmd->add_option("--box", o->box, "Keep points inside XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX (m)")->expected(6)->delimiter(',');
  cmd->add_option("--subsample", o->subsample, "Subsample each frame to N points (short clouds are padded)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--sampling", o->sampling, "Subsampling: random or fps")
      ->check(CLI::IsMember({"random", "fps"}))
      ->capture_default_str();
  cmd->add_flag("--centre", o->centre, "Subtract the mean of (frame 1) from every point");
  cmd->add_flag("--drop-non-finite", o->drop_non_finite, "Drop NaN/Inf points instead of rejecting the file");
  cmd->add_option("--seed", o->seed, "Seed of random subsampling and RANSAC")->capture_default_str();
  cmd->add_option("--layout", o->layout, "Pair .npz layout to write: kitti or flyingthings")
      ->check(CLI::IsMember({"kitti", "flyingthings"}))
      ->capture_default_str();
  add_log_options(cmd, o->format, o->scene);
  cmd->callback([o, &global] {
    if (!o->range.empty() && !(o->range[0] <= o->range[1])) {
      throw CLI::ValidationError("--range", "MIN must not exceed MAX");
    }
    if (fs::is_directory(o->input)) {
      io::ReadOptions read;
      read.drop_non_finite = o->drop_non_finite;
      auto logs = open_logs(o->input, o->format, o->scene, read);
      if (!logs) throw core::FileError(o->input, "is not a driving log; " + io::log_layouts_help());
      convert_log(*logs, *o, global);
      return;
    }
    if (!o->format.empty()) throw CLI::ValidationError("--format", "applies to a log folder, not to " + o->input);
    if (is_pair_file(o->input)) {
      convert_pair(*o);
    } else {
      convert_cloud(*o);
    }
  });
}

}  // namespace sceneflow::cli
