// `sceneflow render`: pictures of a pair like the paper's figures — frame t
// (red), frame t+1 (green) and frame t moved by a flow (blue) — plus a view
// coloured by the flow itself.

#include <fmt/core.h>

#include <map>
#include <string>
#include <vector>

#include "commands.hpp"
#include "render_support.hpp"
#include "sceneflow/core/error.hpp"
#include "sceneflow/data/transforms.hpp"
#include "sceneflow/infer/predict.hpp"
#include "sceneflow/io/arrays.hpp"
#include "sceneflow/io/npy.hpp"
#include "sceneflow/io/pair_file.hpp"
#include "sceneflow/nn/model_file.hpp"

namespace sceneflow::cli {

namespace {

struct RenderArgs {
  std::string input;
  std::string output;
  std::string model;
  std::string flow;
  std::string ground = "none";
  float height_threshold = -1.4f;
  std::int64_t num_points = 2048;
  std::string protocol = "interpolate";
};

}  // namespace

void render_pair_views(const core::FramePair& pair, const std::vector<NamedFlow>& flows, const std::string& path) {
  std::vector<viz::Panel> panels;
  for (const auto& named : flows) {
    for (const auto kind : {viz::ViewKind::kBirdsEye, viz::ViewKind::kPerspective}) {
      viz::Panel panel;
      panel.view.kind = kind;
      panel.view.title = named.name + (kind == viz::ViewKind::kBirdsEye ? " (bird's-eye)" : " (perspective)");
      panel.layers = viz::pair_layers(pair.pos1, pair.pos2, named.flow, "t + " + named.name);
      panels.push_back(std::move(panel));
    }
  }
  if (!flows.empty()) {
    viz::Panel coloured;
    coloured.view.title = flows.front().name + ": colour = flow direction, saturation = magnitude";
    viz::CloudLayer layer;
    layer.points = pair.pos1;
    layer.colours = viz::flow_colours(flows.front().flow);
    layer.point_radius = 1.5;
    coloured.layers.push_back(std::move(layer));
    panels.push_back(std::move(coloured));
  }
  viz::write_render_png(panels, path, 2);
}

void render_pair_views_without_ground(const core::FramePair& pair, std::vector<NamedFlow> flows,
                                      const data::GroundRemovalOptions& ground, const std::string& path) {
  const data::Indices keep1 = data::non_ground(pair.pos1, ground, data::ground_labels(pair.labels));
  const data::Indices keep2 = data::non_ground(pair.pos2, ground, data::ground_labels(pair.labels2));
  core::FramePair frames;
  frames.pos1 = pair.pos1;
  frames.pos2 = pair.pos2;
  for (auto& named : flows) named.flow = core::select_rows(named.flow, keep1);
  render_pair_views(core::select_points(frames, keep1, keep2), flows, path);
}

void add_render_command(CLI::App& app, const GlobalOptions& global) {
  auto* cmd = app.add_subcommand("render", "Draw a pair: frame t, frame t+1 and frame t moved by a flow, as PNG");
  auto a = std::make_shared<RenderArgs>();
  cmd->add_option("input", a->input, "Pair file (.npz)")->required()->check(CLI::ExistingFile);
  cmd->add_option("--out,-o", a->output, "Output PNG")->required();
  cmd->add_option("--model,-m", a->model, "Draw this model's prediction")->check(CLI::ExistingFile);
  cmd->add_option("--flow", a->flow, "Draw this flow ([N1,3] .npy, e.g. from `sceneflow infer -o`)")
      ->check(CLI::ExistingFile);
  add_ground_options(cmd, a->ground, a->height_threshold, "Leave out ground");
  cmd->add_option("--num-points", a->num_points, "Points per frame the model sees (default 2048)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--protocol", a->protocol, "Inference protocol for --model: interpolate, chunks-all")
      ->check(CLI::IsMember({"interpolate", "chunks-all"}))
      ->capture_default_str();
  cmd->callback([a, &global] {
    core::FramePair pair = io::read_pair(a->input);
    std::vector<NamedFlow> flows;
    if (!a->flow.empty()) {
      core::Points flow = io::points_from_array(io::read_npy(a->flow), a->flow, "flow");
      if (flow.rows() != pair.pos1.rows()) {
        throw core::FileError(a->flow, fmt::format("has {} rows but frame t has {} points", flow.rows(),
                                                   pair.pos1.rows()));
      }
      pair.flow.reset();
      flows.push_back({"given flow", std::move(flow)});
    }
    data::GroundRemovalOptions ground;
    ground.method = data::parse_ground_removal(a->ground, "--ground");
    ground.height_threshold = a->height_threshold;
    if (!a->model.empty()) {
      nn::FlowNet3D model = nn::load_model(a->model);
      infer::InferenceOptions options;
      options.num_points = a->num_points;
      options.protocol = infer::parse_protocol(a->protocol, "--protocol");
      options.ground = ground;
      options.device = checked_device(global);
      flows.insert(flows.begin(), {"prediction", infer::predict_flow(model, pair, options).flow});
    }
    if (pair.flow) flows.push_back({"ground truth", *pair.flow});
    if (flows.empty()) throw CLI::ValidationError("--model", "nothing to draw: give --model or --flow, or a labeled pair");
    render_pair_views_without_ground(pair, std::move(flows), ground, a->output);
    fmt::print("wrote {}\n", a->output);
  });
}

}  // namespace sceneflow::cli
