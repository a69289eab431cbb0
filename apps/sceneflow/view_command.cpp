// `sceneflow view`: one self-contained HTML file to look at a pair, a pair and a predicted flow, or a folder of
// pairs with the matching `infer` output folder, in 3D in the browser.

#include <fmt/core.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "commands.hpp"
#include "sceneflow/core/error.hpp"
#include "sceneflow/io/arrays.hpp"
#include "sceneflow/io/npy.hpp"
#include "sceneflow/io/pair_file.hpp"
#include "viewer_support.hpp"

namespace sceneflow::cli {

namespace {

namespace fs = std::filesystem;

struct ViewArgs {
  std::string input;
  std::string flow;
  std::string output;
  std::string title;
  std::string ground = "none";
  float height_threshold = -1.4f;
  std::int64_t arrows = 2000;
  std::int64_t max_points = 0;
  double error_scale = 0.3;
  bool drop_non_finite = false;
};

data::Indices even_subsample(std::int64_t n, std::int64_t max_points) {
  const std::int64_t keep = max_points > 0 ? std::min(n, max_points) : n;
  data::Indices out(static_cast<std::size_t>(keep));
  for (std::int64_t k = 0; k < keep; ++k) out[static_cast<std::size_t>(k)] = k * n / keep;
  return out;
}

data::Indices compose(const data::Indices& outer, const data::Indices& inner) {
  data::Indices out;
  out.reserve(inner.size());
  for (const auto i : inner) out.push_back(outer[static_cast<std::size_t>(i)]);
  return out;
}

// A predicted flow read from `path` for a frame t of `rows` points: [N1,3], finite.
core::Points read_flow(const std::string& path, std::int64_t rows) {
  core::Points flow = io::points_from_array(io::read_npy(path), path, "flow");
  if (flow.rows() != rows) {
    throw core::FileError(path,
                          fmt::format("has {} flow rows but frame t of the pair has {} points", flow.rows(), rows));
  }
  for (Eigen::Index i = 0; i < flow.rows(); ++i) {
    if (!flow.row(i).allFinite()) throw core::FileError(path, fmt::format("flow row {} is not finite", i));
  }
  return flow;
}

void run_view(const ViewArgs& a) {
  io::ReadOptions read;
  read.drop_non_finite = a.drop_non_finite;
  data::GroundRemovalOptions ground;
  ground.method = data::parse_ground_removal(a.ground, "--ground");
  ground.height_threshold = a.height_threshold;
  const viz::ViewerAssets assets = viewer_assets();  // before any reading: a missing three.js fails fast

  std::vector<std::string> pairs;
  const bool folder = fs::is_directory(a.input);
  if (folder) {
    for (const auto& entry : fs::directory_iterator(a.input)) {
      if (entry.is_regular_file() && entry.path().extension() == ".npz") pairs.push_back(entry.path().string());
    }
    std::sort(pairs.begin(), pairs.end());
    if (pairs.empty()) throw core::FileError(a.input, "holds no .npz pair files");
    if (!a.flow.empty() && !fs::is_directory(a.flow)) {
      throw CLI::ValidationError(
          "--flow", "with a folder of pairs, give the folder `sceneflow infer -o` wrote, not '" + a.flow + "'");
    }
  } else {
    pairs.push_back(a.input);
    if (!a.flow.empty() && fs::is_directory(a.flow)) {
      throw CLI::ValidationError("--flow", "with one pair, give one flow file (.npy), not the folder '" + a.flow + "'");
    }
  }

  std::vector<viz::ViewerFrame> frames;
  for (const std::string& file : pairs) {
    const core::FramePair pair = io::read_pair(file, read);
    const std::string stem = fs::path(file).stem().string();
    std::vector<NamedFlow> predictions;
    if (!a.flow.empty()) {
      const std::string flow_path = folder ? (fs::path(a.flow) / (stem + ".npy")).string() : a.flow;
      if (!fs::exists(flow_path)) {
        throw core::FileError(flow_path, "no such file: --flow " + a.flow + " has no flow for the pair " + file);
      }
      predictions.push_back({"prediction", read_flow(flow_path, pair.pos1.rows())});
    }
    frames.push_back(viewer_frame(stem, pair, predictions, ground, a.max_points));
  }
  viz::ViewerOptions options;
  options.title = a.title.empty() ? fs::path(a.input).filename().string() : a.title;
  options.arrow_count = a.arrows;
  options.error_scale_m = a.error_scale;
  viz::write_viewer_html(a.output, frames, options, assets);
  std::int64_t points = 0;
  for (const auto& f : frames) points += f.pos1.rows() + f.pos2.rows();
  fmt::print("wrote {} ({} pairs, {} points, {:.1f} MB)\n", a.output, frames.size(), points,
             static_cast<double>(fs::file_size(a.output)) / 1e6);
}

}  // namespace

std::vector<std::string> viewer_asset_folders() {
  std::vector<std::string> folders;
  if (const char* dir = std::getenv("SCENEFLOW_VIEWER_DIR"); dir != nullptr && *dir != '\0') folders.push_back(dir);
  const fs::path exe = executable_folder();
  if (!exe.empty()) folders.push_back((exe.parent_path() / "share" / "sceneflow" / "viewer").string());
#ifdef SCENEFLOW_SOURCE_DIR
  folders.push_back(SCENEFLOW_SOURCE_DIR);
#endif
  return folders;
}

viz::ViewerAssets viewer_assets() { return viz::find_viewer_assets(viewer_asset_folders()); }

viz::ViewerFrame viewer_frame(const std::string& name, const core::FramePair& pair,
                              const std::vector<NamedFlow>& predictions, const data::GroundRemovalOptions& ground,
                              std::int64_t max_points) {
  data::Indices keep1 = data::non_ground(pair.pos1, ground, data::ground_labels(pair.labels));
  data::Indices keep2 = data::non_ground(pair.pos2, ground, data::ground_labels(pair.labels2));
  keep1 = compose(keep1, even_subsample(static_cast<std::int64_t>(keep1.size()), max_points));
  keep2 = compose(keep2, even_subsample(static_cast<std::int64_t>(keep2.size()), max_points));
  viz::ViewerFrame frame;
  frame.name = name;
  frame.pos1 = core::select_rows(pair.pos1, keep1);
  frame.pos2 = core::select_rows(pair.pos2, keep2);
  for (const NamedFlow& p : predictions) {
    if (p.flow.rows() != pair.pos1.rows()) {
      throw core::Error(fmt::format("{}: flow '{}' has {} rows but frame t has {} points", name, p.name, p.flow.rows(),
                                    pair.pos1.rows()));
    }
    frame.predictions.push_back({p.name, core::select_rows(p.flow, keep1)});
  }
  if (pair.flow) frame.ground_truth = core::select_rows(*pair.flow, keep1);
  return frame;
}

void add_view_command(CLI::App& app, const GlobalOptions& global) {
  (void)global;
  auto* cmd = app.add_subcommand(
      "view",
      "Write an interactive 3D viewer (one self-contained HTML file) of a pair, a pair and a flow, or a folder");
  auto a = std::make_shared<ViewArgs>();
  cmd->add_option("input", a->input, "A pair file (.npz), or a folder of pair files (a timeline of them)")
      ->required()
      ->check(CLI::ExistingPath);
  cmd->add_option("--flow", a->flow,
                  "Predicted flow: a [N1,3] .npy for one pair, or for a folder the folder `sceneflow infer -o` wrote "
                  "(<pair stem>.npy each)")
      ->check(CLI::ExistingPath);
  cmd->add_option("--out,-o", a->output, "Output HTML file")->required();
  cmd->add_option("--title", a->title, "Page title (default: the input's name)");
  cmd->add_option("--arrows", a->arrows, "Frame-t points drawn with a flow arrow (an even subsample; 0: none)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--max-points", a->max_points, "Keep at most this many points per frame (an even subsample; 0: all)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--error-scale", a->error_scale, "End-point error (m) drawn fully red in the error colouring")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  add_ground_options(cmd, a->ground, a->height_threshold, "Leave out ground");
  cmd->add_flag("--drop-non-finite", a->drop_non_finite, "Drop NaN/Inf points of the pairs instead of rejecting them");
  cmd->callback([a] {
    if (a->output.size() < 5 || a->output.substr(a->output.size() - 5) != ".html") {
      throw CLI::ValidationError("--out", "the viewer is an .html file, got '" + a->output + "'");
    }
    run_view(*a);
  });
}

}  // namespace sceneflow::cli
