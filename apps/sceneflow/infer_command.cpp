// `sceneflow infer`: scene flow for every point of the first frame of a pair,
// from a model file; metrics when ground truth is at hand.

#include <fmt/core.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <functional>
#include <future>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "commands.hpp"
#include "render_support.hpp"
#include "sceneflow/core/error.hpp"
#include "sceneflow/io/atomic_file.hpp"
#include "sceneflow/infer/predict.hpp"
#include "sceneflow/infer/pipeline.hpp"
#include "sceneflow/infer/refine.hpp"
#include "sceneflow/infer/stream.hpp"
#include "sceneflow/io/arrays.hpp"
#include "sceneflow/io/cloud_file.hpp"
#include "sceneflow/io/npy.hpp"
#include "sceneflow/io/pair_file.hpp"
#include "sceneflow/io/poses.hpp"
#include "sceneflow/io/scene_flow_npz.hpp"
#include "sceneflow/metrics/flow_metrics.hpp"
#include "sceneflow/nn/allocator.hpp"
#include "sceneflow/nn/model_file.hpp"
#include "sceneflow/registration/ego_motion.hpp"
#include "sceneflow/viz/flow_colour.hpp"
#include "viewer_support.hpp"

namespace sceneflow::cli {

namespace {

namespace fs = std::filesystem;

struct InferArgs {
  std::string model;
  std::vector<std::string> inputs;
  std::string output;
  std::string gt;
  std::string protocol = "interpolate";
  std::int64_t num_points = 2048;
  std::string sampling = "fps";
  std::int64_t batch_size = 8;
  std::string ground = "none";
  float height_threshold = -1.4f;
  std::string ground_flow = "rigid";
  std::string ego_motion = "none";
  std::string deskew = "auto";
  bool deskew_flow = false;
  double sweep_rate = 10.0;
  registration::OdometryOptions odometry;
  std::string icp_metric = "point-to-plane";
  double icp_voxel = 0.0;
  double icp_search = registration::TranslationSearchOptions{}.radius;
  std::string refine = "none";
  infer::RefineOptions refine_settings;  // --tto-*, --cluster-search
  double max_range = 0.0;
  double fov = 360.0;
  double gate_threshold = 0.0;
  std::string network_scope = "everywhere";
  int passes = 1;
  std::string features = "none";
  std::uint64_t seed = 0;
  bool drop_non_finite = false;
  std::string render;
  std::string view;           // --view: one viewer file for every pair
  std::string pseudo_labels;  // --pseudo-labels: a folder of pair files labeled by the estimate
  std::string format;         // --format: read the folder as a log of this layout
  std::string scene;          // --scene (nuScenes)
};

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

void write_prediction(const std::string& path, const core::FramePair& pair, const infer::FlowPrediction& p) {
  if (ends_with(path, ".npy")) {
    io::write_npy(path, io::array_from_points(p.flow));
    return;
  }
  if (!ends_with(path, ".ply")) throw core::FileError(path, "output must end in .npy (flow [N1,3]) or .ply");
  core::PointCloud cloud;
  cloud.xyz = pair.pos1;
  const char* names[] = {"flow_x", "flow_y", "flow_z"};
  for (int c = 0; c < 3; ++c) {
    auto& field = cloud.fields[names[c]];
    field.resize(static_cast<std::size_t>(p.flow.rows()));
    for (Eigen::Index i = 0; i < p.flow.rows(); ++i) field[static_cast<std::size_t>(i)] = p.flow(i, c);
  }
  const auto colours = viz::flow_colours(p.flow);
  const char* channels[] = {"red", "green", "blue"};
  for (int c = 0; c < 3; ++c) {
    auto& field = cloud.fields[channels[c]];
    field.resize(colours.size());
    for (std::size_t i = 0; i < colours.size(); ++i) field[i] = colours[i][static_cast<std::size_t>(c)];
  }
  io::write_cloud(path, cloud);
}

// The ego motion beside the pair's output (`<flow file>.ego.json`: T, and where it was registered its fit), and a
// warning on stderr where that fit is poor: a wrong ego motion is never silent.
void report_ego_motion(const std::string& name, const infer::FlowPrediction& p, const std::string& flow_path) {
  if (!p.ego_motion) return;
  std::string why;
  const bool poor = p.ego_fit && registration::is_poor(*p.ego_fit, registration::FitQualityOptions{}, &why);
  if (poor) {
    fmt::print(stderr, "sceneflow: warning: {}: the ego motion fits poorly ({}); it may be wrong\n", name, why);
  }
  if (flow_path.empty()) return;
  const Eigen::Matrix4d m = p.ego_motion->matrix();
  nlohmann::json j;
  j["ego_motion"] = nlohmann::json::array();
  for (int r = 0; r < 4; ++r) j["ego_motion"].push_back({m(r, 0), m(r, 1), m(r, 2), m(r, 3)});
  if (p.ego_fit) {
    j["fit"] = {{"inlier_share", p.ego_fit->inlier_share},
                {"rmse_m", p.ego_fit->rmse},
                {"constraint_xyz", {p.ego_fit->constraint.x(), p.ego_fit->constraint.y(), p.ego_fit->constraint.z()}},
                {"weakest_constraint", p.ego_fit->weakest},
                {"registered_points", p.ego_fit->source_points},
                {"poor", poor}};
    if (poor) j["fit"]["why"] = why;
  }
  const std::string text = j.dump(2) + "\n";
  io::write_file_atomically(fs::path(flow_path).replace_extension(".ego.json").string(),
                            std::vector<std::uint8_t>(text.begin(), text.end()));
}

// The pair labeled by the estimate instead of its ground truth, for training without labels: the clouds, their
// colours, Δt and ground labels, the estimated flow as `flow`, and the ego motion the estimate used (the pair's own
// poses when none was estimated). The ground truth and every other label are left out.
core::FramePair pseudo_labelled(const core::FramePair& pair, const infer::FlowPrediction& p) {
  core::FramePair out;
  out.pos1 = pair.pos1;
  out.pos2 = pair.pos2;
  out.color1 = pair.color1;
  out.color2 = pair.color2;
  out.dt = pair.dt;
  out.flow = p.flow;
  out.ego_motion = p.ego_motion ? std::optional<Eigen::Matrix4d>(p.ego_motion->matrix()) : pair.ego_motion;
  if (const auto g = pair.labels.find("ground"); g != pair.labels.end()) out.labels.insert(*g);
  if (const auto g = pair.labels2.find("ground"); g != pair.labels2.end()) out.labels2.insert(*g);
  return out;
}

// The prediction (and the ground truth when known) drawn as `sceneflow render` draws it.
void render_prediction(const std::string& path, const core::FramePair& pair, const infer::FlowPrediction& p,
                       const infer::InferenceOptions& options) {
  std::vector<NamedFlow> flows = {{"prediction", p.flow}};
  if (pair.flow) flows.push_back({"ground truth", *pair.flow});
  render_pair_views_without_ground(pair, std::move(flows), options.ground, path);
}

// Scored points: those the network predicted, ground excluded (ground truth of
// removed ground is not what the paper scores), and those with known ground truth.
metrics::FlowErrorSums score(const core::FramePair& pair, const infer::FlowPrediction& p) {
  std::vector<std::uint8_t> mask(p.predicted.size());
  const auto valid = pair.labels.find("valid");  // ground truth unknown where 0
  const bool has_valid = valid != pair.labels.end() && valid->second.size() == mask.size();
  for (std::size_t i = 0; i < mask.size(); ++i) {
    mask[i] = p.predicted[i] && !p.ground[i] && (!has_valid || valid->second[i] != 0);
  }
  return metrics::flow_error_sums(p.flow, *pair.flow, &mask);
}

void print_metrics(const std::string& label, const metrics::FlowErrorSums& s) {
  fmt::print("{}: EPE3D {:.4f} m  ACC(0.05) {:.2f}%  ACC(0.1) {:.2f}%  Outliers {:.2f}%  ({} points)\n", label, s.epe(),
             100 * s.acc_strict_rate(), 100 * s.acc_relaxed_rate(), 100 * s.outlier_rate(), s.count);
}

infer::InferenceOptions inference_options(const InferArgs& a, const GlobalOptions& global) {
  infer::InferenceOptions o;
  o.protocol = infer::parse_protocol(a.protocol, "--protocol");
  o.num_points = a.num_points;
  o.sampling = infer::parse_sampling(a.sampling, "--sampling");
  o.batch_size = a.batch_size;
  o.seed = a.seed;
  o.ground.method = data::parse_ground_removal(a.ground, "--ground");
  o.ground.height_threshold = a.height_threshold;
  o.ground_flow = infer::parse_ground_flow(a.ground_flow, "--ground-flow");
  // The odometry's motion reaches each pair as its poses' (log_jobs).
  o.ego.source = registration::parse_ego_motion(a.ego_motion == "odometry" ? "poses" : a.ego_motion, "--ego-motion");
  o.ego.icp.metric = registration::parse_icp_metric(a.icp_metric, "--icp-metric");
  o.ego.icp.voxel_size = a.icp_voxel;
  o.ego.search.radius = a.icp_search;
  o.max_range_m = a.max_range;
  o.fov_deg = a.fov;
  o.gate_threshold = a.gate_threshold;
  o.passes = a.passes;
  o.features = data::parse_input_features(a.features, "--features");
  o.device = checked_device(global);
  return o;
}

// One pair of a many-pair run: how to read it and where its outputs go ("" = not written).
struct PairJob {
  std::function<core::FramePair()> read;
  std::string flow_path;
  std::string picture_path;
  std::string name;         // on the viewer's timeline
  std::string pseudo_path;  // the pair file of --pseudo-labels
};

// The viewer of --view: the prediction (and the ground truth when known) of every pair, ground left out as for
// the network.
void write_view(const std::string& path, const std::vector<viz::ViewerFrame>& frames, const viz::ViewerAssets& assets) {
  viz::ViewerOptions o;
  o.title = "sceneflow infer: " + (frames.size() == 1 ? frames.front().name : fmt::format("{} pairs", frames.size()));
  viz::write_viewer_html(path, frames, o, assets);
}

// One line for a many-pair run: pairs, points, time per pair, pairs/s, latency (median, 90th percentile; `latency`
// says from when), peak memory.
void print_run_summary(std::vector<double> latencies, std::int64_t points, double seconds, const std::string& latency) {
  const double pairs = static_cast<double>(std::max<std::size_t>(1, latencies.size()));
  std::sort(latencies.begin(), latencies.end());
  const auto quantile = [&](double q) {
    return latencies.empty() ? 0.0 : latencies[static_cast<std::size_t>(q * static_cast<double>(latencies.size() - 1))];
  };
  fmt::print("{} pairs, {:.0f} points per pair: {:.2f} s per pair ({:.2f} pairs/s; latency median {:.0f} ms, 90th "
             "percentile {:.0f} ms, {}), peak memory {:.2f} GB\n",
             latencies.size(), static_cast<double>(points) / pairs, seconds / pairs, pairs / std::max(seconds, 1e-9),
             1e3 * quantile(0.5), 1e3 * quantile(0.9), latency, static_cast<double>(peak_memory_bytes()) / 1e9);
}

// Folder of pair files or driving log: every pair, its outputs, then one line of time per pair and peak memory,
// and the metrics over the pairs with ground truth.
void infer_pairs(const std::vector<PairJob>& jobs, const infer::Pipeline& pipeline, const GlobalOptions& global,
                 const std::string& view) {
  const infer::InferenceOptions& options = pipeline.options().inference;
  std::optional<viz::ViewerAssets> assets;
  if (!view.empty()) assets = viewer_assets();
  std::vector<viz::ViewerFrame> frames;
  metrics::FlowErrorSums total;
  bool labeled = false;
  std::int64_t points = 0;
  std::vector<double> latencies;  // s per pair, from reading it to its last output
  const auto start = std::chrono::steady_clock::now();
  ProgressDisplay progress("infer", global);
  for (std::size_t i = 0; i < jobs.size(); ++i) {
    const auto pair_start = std::chrono::steady_clock::now();
    const core::FramePair pair = jobs[i].read();
    const infer::FlowPrediction p = pipeline.run(pair);
    if (!jobs[i].flow_path.empty()) write_prediction(jobs[i].flow_path, pair, p);
    report_ego_motion(jobs[i].name, p, jobs[i].flow_path);
    if (!jobs[i].picture_path.empty()) render_prediction(jobs[i].picture_path, pair, p, options);
    if (!jobs[i].pseudo_path.empty()) io::write_kitti_sceneflow(jobs[i].pseudo_path, pseudo_labelled(pair, p));
    if (assets) frames.push_back(viewer_frame(jobs[i].name, pair, {{"prediction", p.flow}}, options.ground));
    if (pair.flow) {
      labeled = true;
      total.add(score(pair, p));
    }
    points += pair.pos1.rows();
    latencies.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - pair_start).count());
    progress.update(static_cast<std::int64_t>(i + 1), static_cast<std::int64_t>(jobs.size()));
  }
  progress.finish();
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  print_run_summary(latencies, points, seconds, "reading included");
  if (labeled) print_metrics(fmt::format("{} pairs", jobs.size()), total);
  if (assets) {
    write_view(view, frames, *assets);
    fmt::print("wrote {}\n", view);
  }
}

// The label-free pipeline streamed over each log (infer/stream.hpp): every sweep read once, the next one read
// while the current pair is computed, its ground found once, the odometry carried from sweep to sweep. The flows
// are those of the pair-by-pair path; the outputs are the flows (and their .ego.json) under --out.
void infer_stream(const std::vector<NamedLog>& logs, const InferArgs& a, const GlobalOptions& global,
                  const infer::InferenceOptions& options, const infer::RefineOptions& refine) {
  std::int64_t total = 0, points = 0;
  for (const NamedLog& l : logs) total += l.log.num_pairs();
  std::vector<double> latencies;
  const auto start = std::chrono::steady_clock::now();
  ProgressDisplay progress("infer", global);
  for (const NamedLog& l : logs) {
    infer::StreamOptions o;
    o.ground = options.ground;
    o.refine = refine;
    o.odometry = a.odometry;
    o.odometry.deskew = a.deskew == "on" || (a.deskew == "auto" && l.log.format() == io::LogFormat::kKitti);
    infer::LabelFreeStream stream(o);
    const fs::path out = a.output.empty() ? fs::path() : fs::path(a.output) / l.name;
    if (!out.empty()) fs::create_directories(out);
    const std::int64_t sweeps = l.log.size();
    const auto read = [&log = l.log](std::int64_t k) { return log.sweep(k).xyz; };
    std::future<core::Points> next = std::async(std::launch::async, read, 0);
    double sigma = 0, matched = 0;
    for (std::int64_t k = 0; k < sweeps; ++k) {
      core::Points sweep = next.get();
      const auto arrived = std::chrono::steady_clock::now();
      if (k + 1 < sweeps) next = std::async(std::launch::async, read, k + 1);
      const std::string& name = l.log.sweeps()[static_cast<std::size_t>(std::max<std::int64_t>(0, k - 1))].name;
      const std::optional<infer::StreamPair> p = [&] {
        try {
          return stream.push(std::move(sweep));
        } catch (const core::FileError&) {
          throw;
        } catch (const core::Error& e) {
          throw core::FileError(l.log.sweeps()[static_cast<std::size_t>(k)].path, e.what());
        }
      }();
      sigma += stream.last_step().sigma;
      if (k > 0 && stream.last_step().source_points > 0) {
        matched += static_cast<double>(stream.last_step().correspondences) / stream.last_step().source_points;
      }
      if (!p) continue;
      const std::string flow_path = out.empty() ? "" : (out / (name + ".npy")).string();
      if (!flow_path.empty()) write_prediction(flow_path, p->pair, p->prediction);
      report_ego_motion(l.name.empty() ? name : l.name + "/" + name, p->prediction, flow_path);
      points += p->pair.pos1.rows();
      latencies.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - arrived).count());
      progress.update(static_cast<std::int64_t>(latencies.size()), total);
    }
    fmt::print(stderr,
               "odometry{}: {} sweeps, streamed{}; mean threshold {:.3f} m, {:.0f} % of the source points within the "
               "final distance of the map\n",
               l.name.empty() ? "" : " (" + l.name + ")", sweeps, o.odometry.deskew ? ", deskewed" : "",
               sigma / static_cast<double>(std::max<std::int64_t>(1, sweeps)),
               100 * matched / std::max<double>(1.0, static_cast<double>(sweeps - 1)));
  }
  progress.finish();
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  print_run_summary(latencies, points, seconds, "from a sweep's arrival, its reading overlapped");
}

// The pairs of consecutive sweeps of every log: <sweep name>.npy / .png under --out / --render (a subfolder per
// scene of a nuScenes dataroot).
std::vector<PairJob> log_jobs(const std::vector<NamedLog>& logs, const InferArgs& a, const GlobalOptions& global) {
  std::vector<PairJob> jobs;
  for (const NamedLog& l : logs) {
    // --ego-motion odometry: the sequence odometry's poses, shared by the log's jobs.
    std::shared_ptr<const std::vector<Eigen::Matrix4d>> poses;
    if (a.ego_motion == "odometry") {
      poses = std::make_shared<const std::vector<Eigen::Matrix4d>>(log_odometry(l, a.odometry, a.deskew, 0, global));
    }
    const fs::path out = a.output.empty() ? fs::path() : fs::path(a.output) / l.name;
    const fs::path pictures = a.render.empty() ? fs::path() : fs::path(a.render) / l.name;
    const fs::path pseudo = a.pseudo_labels.empty() ? fs::path() : fs::path(a.pseudo_labels) / l.name;
    if (!out.empty()) fs::create_directories(out);
    if (!pictures.empty()) fs::create_directories(pictures);
    if (!pseudo.empty()) fs::create_directories(pseudo);
    for (std::int64_t i = 0; i < l.log.num_pairs(); ++i) {
      const std::string& name = l.log.sweeps()[static_cast<std::size_t>(i)].name;
      jobs.push_back({[&log = l.log, i, poses] {
                        core::FramePair pair = log.pair(i);
                        if (poses) {
                          const auto k = static_cast<std::size_t>(i);
                          pair.ego_motion = io::relative_motion((*poses)[k], (*poses)[k + 1]);
                        }
                        return pair;
                      },
                      out.empty() ? "" : (out / (name + ".npy")).string(),
                      pictures.empty() ? "" : (pictures / (name + ".png")).string(),
                      l.name.empty() ? name : l.name + "/" + name,
                      pseudo.empty() ? "" : (pseudo / (name + ".npz")).string()});
    }
  }
  return jobs;
}

// The .npz pair files of a folder: <stem>.npy / .png under --out / --render.
std::vector<PairJob> pair_file_jobs(const std::string& folder, const InferArgs& a, const io::ReadOptions& read) {
  std::vector<std::string> files;
  for (const auto& entry : fs::directory_iterator(folder)) {
    if (entry.is_regular_file() && entry.path().extension() == ".npz") files.push_back(entry.path().string());
  }
  std::sort(files.begin(), files.end());
  if (files.empty()) {
    throw core::FileError(folder, "holds no .npz pair files and is not a driving log; " + io::log_layouts_help());
  }
  if (!a.output.empty()) fs::create_directories(a.output);
  if (!a.render.empty()) fs::create_directories(a.render);
  if (!a.pseudo_labels.empty()) fs::create_directories(a.pseudo_labels);
  std::vector<PairJob> jobs;
  for (const std::string& file : files) {
    const std::string stem = fs::path(file).stem().string();
    jobs.push_back({[file, read] { return io::read_pair(file, read); },
                    a.output.empty() ? "" : (fs::path(a.output) / (stem + ".npy")).string(),
                    a.render.empty() ? "" : (fs::path(a.render) / (stem + ".png")).string(), stem,
                    a.pseudo_labels.empty() ? "" : (fs::path(a.pseudo_labels) / (stem + ".npz")).string()});
  }
  return jobs;
}

void run_infer(const InferArgs& a, const GlobalOptions& global) {
  const infer::InferenceOptions options = inference_options(a, global);
  infer::RefineOptions refine;
  refine.method = infer::parse_refinement(a.refine, "--refine");
  refine.tto = a.refine_settings.tto;
  refine.clusters = a.refine_settings.clusters;
  refine.rigid = a.refine_settings.rigid;
  const bool batch = a.inputs.size() == 1 && fs::is_directory(a.inputs[0]);
  if (!a.render.empty() && !batch && !ends_with(a.render, ".png")) {
    throw CLI::ValidationError("--render", "the picture must be a .png file, got '" + a.render + "'");
  }
  if (!a.view.empty() && !ends_with(a.view, ".html")) {
    throw CLI::ValidationError("--view", "the viewer is an .html file, got '" + a.view + "'");
  }
  if (!a.pseudo_labels.empty() && fs::exists(a.pseudo_labels)) {
    // Never over the input: the labeled pairs must not replace the pairs they came from.
    const fs::path input = batch ? fs::path(a.inputs[0]) : fs::path(a.inputs[0]).parent_path();
    if (fs::equivalent(fs::absolute(input), fs::absolute(a.pseudo_labels))) {
      throw CLI::ValidationError("--pseudo-labels", "'" + a.pseudo_labels + "' is the input's folder; give another");
    }
  }
  if (a.deskew_flow && options.ego.source == registration::EgoMotion::kNone) {
    throw CLI::ValidationError("--deskew-flow", "deskews by the pipeline's ego motion: give --ego-motion icp|poses|odometry");
  }
  if (a.model.empty()) {
    if (options.ego.source == registration::EgoMotion::kNone) {
      throw CLI::ValidationError("--model",
                                 "give a model, or --ego-motion icp|poses|odometry for the rigid flow without a network");
    }
    if (infer::uses_test_time(refine.method)) {
      throw CLI::ValidationError("--refine", to_string(refine.method) + " fine-tunes the network: it needs --model");
    }
  }
  if (infer::uses_clusters(refine.method) && options.ground.method == data::GroundRemoval::kNone && !global.quiet) {
    // Not an error (a cloud may hold no ground), but the default --ground none is the usual mistake here.
    fmt::print(stderr,
               "sceneflow: warning: --refine {} without --ground: the ground links every object into one cluster; "
               "give --ground ransac (map for an Argoverse 2 log, labels where the pairs carry them)\n",
               to_string(refine.method));
  }
  // --deskew-flow: the sweeps' rate when the flow is estimated between deskewed frames; empty: as recorded.
  const std::optional<double> deskew = a.deskew_flow ? std::optional<double>(a.sweep_rate) : std::nullopt;
  nn::configure_allocator();
  std::optional<nn::FlowNet3D> loaded;
  if (!a.model.empty()) loaded.emplace(nn::load_model(a.model));
  nn::FlowNet3D* model = loaded ? &*loaded : nullptr;
  check_gate_threshold(a.gate_threshold, model, a.model);
  // The library's pipeline of a pair (the Python module runs the same): the network or the rigid ego flow, the
  // refinements, and with --deskew-flow all of it between deskewed frames.
  const infer::NetworkScope scope = infer::parse_network_scope(a.network_scope, "--network-scope");
  if (scope == infer::NetworkScope::kUnexplained && model == nullptr) {
    throw CLI::ValidationError("--network-scope", "unexplained says where a network runs: give --model");
  }
  const infer::Pipeline pipeline(infer::PipelineOptions{options, refine, deskew, scope}, model);
  io::ReadOptions read;
  read.drop_non_finite = a.drop_non_finite;

  if (batch) {
    // A driving log, or a folder of pair files: one output per pair in --out (a folder).
    if (auto logs = open_logs(a.inputs[0], a.format, a.scene, read)) {
      // Without a network, under the odometry, the label-free pipeline streams over the log; whatever needs the
      // pairs themselves (pictures, the viewer, pseudo-labels, labels or a map for the ground) goes pair by pair.
      const bool streams = model == nullptr && a.ego_motion == "odometry" && !deskew && a.render.empty() &&
                           a.view.empty() && a.pseudo_labels.empty() &&
                           options.ground.method != data::GroundRemoval::kLabels;
      if (streams) {
        infer_stream(*logs, a, global, options, refine);
        return;
      }
      infer_pairs(log_jobs(*logs, a, global), pipeline, global, a.view);
    } else {
      if (a.ego_motion == "odometry") {
        throw CLI::ValidationError("--ego-motion", "odometry runs over a driving log's sweeps, not over pair files");
      }
      infer_pairs(pair_file_jobs(a.inputs[0], a, read), pipeline, global, a.view);
    }
    return;
  }
  if (!a.format.empty()) throw CLI::ValidationError("--format", "applies to a log folder, not to " + a.inputs[0]);
  if (a.ego_motion == "odometry") {
    throw CLI::ValidationError("--ego-motion", "odometry runs over a driving log's sweeps, not over one pair");
  }
  if (!a.output.empty() && !ends_with(a.output, ".npy") && !ends_with(a.output, ".ply")) {
    // Before the network runs, so that a mistyped name costs nothing.
    throw core::FileError(a.output, "output must end in .npy (flow [N1,3]) or .ply");
  }

  core::FramePair pair;
  if (a.inputs.size() == 1) {
    pair = io::read_pair(a.inputs[0], read);
  } else if (a.inputs.size() == 2) {
    pair.pos1 = io::read_cloud(a.inputs[0], read).xyz;
    pair.pos2 = io::read_cloud(a.inputs[1], read).xyz;
  } else {
    throw CLI::ValidationError("inputs", "give one pair file, two sweeps, or one folder of pair files");
  }
  if (!a.gt.empty()) {
    pair.flow = io::points_from_array(io::read_npy(a.gt), a.gt, "flow");
    if (pair.flow->rows() != pair.pos1.rows()) {
      throw core::FileError(
          a.gt, fmt::format("has {} flow rows but the first frame has {} points", pair.flow->rows(), pair.pos1.rows()));
    }
  }
  std::optional<viz::ViewerAssets> assets;
  if (!a.view.empty()) assets = viewer_assets();  // a missing three.js fails before the network runs
  const auto start = std::chrono::steady_clock::now();
  const infer::FlowPrediction p = pipeline.run(pair);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::int64_t predicted = 0;
  for (auto v : p.predicted) predicted += v;
  fmt::print("{} points at t, {} at t+1: flow for {} points ({}) in {:.2f} s, peak memory {:.2f} GB\n",
             pair.pos1.rows(), pair.pos2.rows(), predicted,
             model != nullptr ? infer::to_string(options.protocol) : "rigid, no network", seconds,
             static_cast<double>(peak_memory_bytes()) / 1e9);
  if (!a.output.empty()) {
    write_prediction(a.output, pair, p);
    fmt::print("wrote {}\n", a.output);
  }
  report_ego_motion(fs::path(a.inputs[0]).filename().string(), p, a.output);
  if (!a.render.empty()) {
    render_prediction(a.render, pair, p, options);
    fmt::print("wrote {}\n", a.render);
  }
  if (!a.pseudo_labels.empty()) {
    fs::create_directories(a.pseudo_labels);
    const std::string path = (fs::path(a.pseudo_labels) / (fs::path(a.inputs[0]).stem().string() + ".npz")).string();
    io::write_kitti_sceneflow(path, pseudo_labelled(pair, p));
    fmt::print("wrote {}\n", path);
  }
  if (assets) {
    const std::string name = fs::path(a.inputs[0]).stem().string();
    write_view(a.view, {viewer_frame(name, pair, {{"prediction", p.flow}}, options.ground)}, *assets);
    fmt::print("wrote {}\n", a.view);
  }
  if (pair.flow) print_metrics("metrics", score(pair, p));
}

}  // namespace

void add_infer_command(CLI::App& app, const GlobalOptions& global) {
  auto* cmd = app.add_subcommand("infer", "Estimate the scene flow of every point of frame t");
  auto a = std::make_shared<InferArgs>();
  cmd->add_option("--model,-m", a->model,
                  "Model file (from `sceneflow train`, or models/*.pt); without one, every point moves with the "
                  "ego motion of --ego-motion icp|poses|odometry (then --refine clusters gives moving objects "
                  "their own)")
      ->check(CLI::ExistingFile);
  cmd->add_option("inputs", a->inputs,
                  "A pair file (.npz, KITTI or FlyingThings layout), two sweeps (t and t+1, any format), "
                  "a folder of pair files (batch mode), or a driving log (Argoverse 2, nuScenes, KITTI, a folder of "
                  "sweeps: the flow of every pair of consecutive sweeps, one <sweep>.npy each in --out)")
      ->required()
      ->check(CLI::ExistingPath);
  cmd->add_option("--out,-o", a->output,
                  "Output: .npy (flow [N1,3]) or .ply (frame t with flow_x/y/z and flow colours); a folder in "
                  "batch mode");
  cmd->add_option("--gt", a->gt, "Ground-truth flow [N1,3] (.npy) for two-sweep input; pair files carry their own")
      ->check(CLI::ExistingFile);
  cmd->add_option("--protocol", a->protocol,
                  "interpolate (this command's default: subsample, predict, interpolate to all points), chunks "
                  "(the paper's KITTI protocol and eval's default: the authors' consecutive N-point windows, tail "
                  "dropped), chunks-all (windows covering every point) or patches (local N-point patches around "
                  "farthest-point seeds, for models trained with sampling: patch)")
      ->check(CLI::IsMember({"interpolate", "chunks", "chunks-all", "patches"}))
      ->capture_default_str();
  cmd->add_option("--num-points", a->num_points, "Points per frame the network sees")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--sampling", a->sampling, "Subsampling for --protocol interpolate: fps or random")
      ->check(CLI::IsMember({"fps", "random"}))
      ->capture_default_str();
  cmd->add_option("--batch-size", a->batch_size, "Windows per forward pass (chunk protocols)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  add_ground_options(cmd, a->ground, a->height_threshold, "Remove ground before inference");
  cmd->add_option("--ground-flow", a->ground_flow,
                  "Flow given to removed ground points: rigid (motion fitted to the rest) or zero")
      ->check(CLI::IsMember({"rigid", "zero"}))
      ->capture_default_str();
  cmd->add_option("--ego-motion", a->ego_motion,
                  "Ego-motion compensation before the network: none (the paper's setting), icp (ICP of the "
                  "non-ground points), poses (the poses stored in the pair file or log) or odometry (a driving "
                  "log's sequence odometry: each sweep registered onto a local map of the sweeps before it); the "
                  "output is the full flow")
      ->check(CLI::IsMember({"none", "icp", "poses", "odometry"}))
      ->capture_default_str();
  add_odometry_options(cmd, a->deskew, a->odometry);
  add_deskew_flow_options(cmd, a->deskew_flow, a->sweep_rate);
  add_icp_metric_option(cmd, a->icp_metric);
  add_icp_voxel_option(cmd, a->icp_voxel);
  add_icp_search_option(cmd, a->icp_search);
  add_network_domain_options(cmd, a->max_range, a->fov);
  add_gate_threshold_option(cmd, a->gate_threshold);
  add_network_scope_option(cmd, a->network_scope);
  add_passes_option(cmd, a->passes);
  add_features_option(cmd, a->features);
  cmd->add_option("--refine", a->refine,
                  "Per-pair refinement of the network's flow: none; clusters (one rigid motion per Euclidean "
                  "cluster of the non-ground points: the fit to the flow, or ICP of the cluster into frame 2 where "
                  "that explains it better); tto (a copy of the network fine-tuned on the pair by the paper's "
                  "self-supervised losses, --tto-steps); tto+clusters (both); rigid (the ego motion, or without one "
                  "the sensor's motion read off the flow by registering frame 1 onto frame 1 moved by it, given to "
                  "the points whose flow agrees; then the clusters' ego motion); rigid+clusters (both)")
      ->check(CLI::IsMember({"none", "clusters", "tto", "tto+clusters", "rigid", "rigid+clusters"}))
      ->capture_default_str();
  add_refinement_options(cmd, a->refine_settings);
  add_log_options(cmd, a->format, a->scene);
  cmd->add_option("--seed", a->seed, "Seed of random sampling")->capture_default_str();
  cmd->add_flag("--drop-non-finite", a->drop_non_finite, "Drop NaN/Inf points instead of rejecting the file");
  cmd->add_option("--render", a->render,
                  "Also draw frame t (red), frame t+1 (green) and frame t moved by the prediction (blue), as "
                  "`sceneflow render` does: a .png file (a folder in batch mode)");
  cmd->add_option("--view", a->view,
                  "Also write an interactive 3D viewer of the prediction (and the ground truth when known), as "
                  "`sceneflow view` does: one .html file (in batch mode, a timeline of every pair)");
  cmd->add_option("--pseudo-labels", a->pseudo_labels,
                  "Also write each pair to this folder as a pair file (<name>.npz) labeled by the estimate: its "
                  "flow as the ground truth and the ego motion it used (ICP's under --ego-motion icp) as the pair's; "
                  "the input's ground truth and labels other than ground are left out. Label-free training data "
                  "for `sceneflow train` (a supervised objective, data.ego_motion: poses)");
  cmd->callback([a, &global] { run_infer(*a, global); });
}

}  // namespace sceneflow::cli
