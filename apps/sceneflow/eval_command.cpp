// `sceneflow eval`: the standard scene-flow metrics of a model (and of the zero-flow and ICP baselines) over a
// labeled dataset, per point and per scene, all / moving / static points, three-way EPE; a table and optionally JSON.

#include <fmt/core.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "commands.hpp"
#include "sceneflow/core/error.hpp"
#include "sceneflow/eval/evaluate.hpp"
#include "sceneflow/eval/journal.hpp"
#include "sceneflow/io/atomic_file.hpp"
#include "sceneflow/io/pair_file.hpp"
#include "sceneflow/nn/allocator.hpp"
#include "sceneflow/nn/model_file.hpp"

namespace sceneflow::cli {

namespace {

namespace fs = std::filesystem;

struct EvalArgs {
  std::string dataset;
  std::vector<std::string> models;
  std::vector<std::string> baselines;
  std::vector<std::string> ego_motions;
  std::string icp_metric = "point-to-plane";
  double icp_voxel = 0.0;
  std::vector<std::string> refinements;
  infer::RefineOptions refine_settings;  // --tto-*, --cluster-search
  infer::NsfpOptions nsfp;
  double max_range = 0.0;
  double fov = 360.0;
  double gate_threshold = 0.0;
  int passes = 1;
  std::string features = "none";
  std::string mean_flow_from;
  std::string protocol = "chunks";
  std::int64_t num_points = 2048;
  std::string sampling = "fps";
  std::int64_t batch_size = 8;
  std::string ground = "auto";
  float height_threshold = -1.4f;
  float moving_threshold = 0.05f;
  std::string json;
  std::string journal;
  bool per_scene = false;
  bool by_object_motion = false;
  std::uint64_t seed = 0;
  bool drop_non_finite = false;
  std::int64_t limit = 0;
};

// "run/model-last.pt": the run folder tells apart models of the same file name.
std::string short_name(const std::string& path) {
  const fs::path p(path);
  return p.has_parent_path() ? (p.parent_path().filename() / p.filename()).string() : p.filename().string();
}

// A prediction made once per pair and shared by every method that starts from it: a model under one ego
// motion, the same network fine-tuned on the pair (tto), a baseline.
struct Stage {
  eval::Predictor predictor;
};

// A scored method: a stage's prediction, optionally refined by the rigid and clusters steps. Its time per pair is the
// stage's plus the refinement's, as if it had run alone.
struct Method {
  std::string name;
  std::string kind;
  std::size_t stage = 0;
  std::optional<infer::RefineOptions> refine;
};

std::string epe_or_dash(const metrics::FlowErrorSums& s) { return s.count > 0 ? fmt::format("{:.4f}", s.epe()) : "-"; }

std::string three_way_or_dash(const eval::ThreeWaySums& s) {
  const double e = s.epe();
  return std::isnan(e) ? "-" : fmt::format("{:.4f}", e);
}

// The Argoverse 2 challenge's three-way EPE of every method whose pairs carry foreground labels.
// with each method's wall time per pair (its prediction and refinement; reading and scoring excluded).
void print_three_way(const std::vector<Method>& methods, const std::vector<eval::EvalResult>& results,
                     const std::vector<double>& seconds_per_pair, const eval::ThreeWayOptions& o) {
  bool any = false;
  for (const auto& r : results) any = any || r.three_way_scenes > 0;
  if (!any) return;
  fmt::print(
      "three-way EPE (m): |x|, |y| <= {} m (close: {} m), dynamic at >= {} m/s of own motion; FD/FS/BS = "
      "foreground dynamic / foreground static / background static, BD not scored\n",
      o.range, o.close_range, o.dynamic_speed);
  fmt::print("{:<40} {:>8} {:>8} {:>8} {:>8}   {:>8} {:>8}   {:>9} {:>9} {:>9} {:>9} {:>8}\n", "", "3-way", "FD", "FS",
             "BS", "close", "close FD", "FD pts", "FS pts", "BS pts", "BD pts", "s/pair");
  for (std::size_t i = 0; i < methods.size(); ++i) {
    const eval::EvalResult& r = results[i];
    if (r.three_way_scenes == 0) continue;
    const eval::ThreeWaySums& f = r.three_way.full;
    const std::string name = methods[i].kind == "model" ? short_name(methods[i].name) : methods[i].name;
    fmt::print("{:<40} {:>8} {:>8} {:>8} {:>8}   {:>8} {:>8}   {:>9} {:>9} {:>9} {:>9} {:>8.3f}\n", name,
               three_way_or_dash(f), epe_or_dash(f.foreground_dynamic), epe_or_dash(f.foreground_static),
               epe_or_dash(f.background_static), three_way_or_dash(r.three_way.close),
               epe_or_dash(r.three_way.close.foreground_dynamic), f.foreground_dynamic.count, f.foreground_static.count,
               f.background_static.count, f.background_dynamic.count, seconds_per_pair[i]);
  }
}

// The moving points' EPE3D by how far their object moved beyond the ego motion (eval::kObjectMotionBinEdges).
void print_by_object_motion(const std::vector<Method>& methods, const std::vector<eval::EvalResult>& results) {
  bool any = false;
  for (const auto& r : results) any = any || r.motion_bin_scenes > 0;
  if (!any) return;
  const auto& edges = eval::kObjectMotionBinEdges;
  fmt::print(
      "moving points by their object's own motion (m: the ground truth less the sensor's motion, from the poses "
      "or else fitted to it): EPE3D m (points)\n");
  fmt::print("{:<40}", "");
  for (std::size_t k = 0; k < edges.size(); ++k) {
    fmt::print(" {:>18}",
               k + 1 < edges.size() ? fmt::format("{}-{}", edges[k], edges[k + 1]) : fmt::format(">= {}", edges[k]));
  }
  fmt::print("  {:>6}\n", "scenes");
  for (std::size_t i = 0; i < methods.size(); ++i) {
    const eval::EvalResult& r = results[i];
    if (r.motion_bin_scenes == 0) continue;
    fmt::print("{:<40}", methods[i].kind == "model" ? short_name(methods[i].name) : methods[i].name);
    for (const auto& b : r.moving_by_motion) fmt::print(" {:>18}", fmt::format("{} ({})", epe_or_dash(b), b.count));
    fmt::print("  {:>6}\n", r.motion_bin_scenes);
  }
}

// "auto": the stored ground mask when the dataset has one (the paper's pre-processing), else none.
data::GroundRemovalOptions ground_options(const EvalArgs& a, const std::string& first_file) {
  data::GroundRemovalOptions g;
  g.height_threshold = a.height_threshold;
  if (a.ground == "auto") {
    const core::FramePair pair = io::read_pair(first_file);
    const bool labeled = pair.labels.count("ground") > 0 && pair.labels2.count("ground") > 0;
    g.method = labeled ? data::GroundRemoval::kLabels : data::GroundRemoval::kNone;
  } else {
    g.method = data::parse_ground_removal(a.ground, "--ground");
  }
  return g;
}

std::string percent(double rate) { return fmt::format("{:.2f}", 100 * rate); }

void print_row(const std::string& method, const std::string& subset, const eval::SubsetSummary& s) {
  const auto& p = s.per_point;
  fmt::print("{:<36} {:<7} {:>9}  {:>8.4f} {:>9} {:>8} {:>8}   {:>6}  {:>8.4f} {:>9} {:>8} {:>8}\n", method, subset,
             p.count, p.epe(), percent(p.acc_strict_rate()), percent(p.acc_relaxed_rate()), percent(p.outlier_rate()),
             s.scenes, s.scene_epe, percent(s.scene_acc_strict), percent(s.scene_acc_relaxed),
             percent(s.scene_outliers));
}

// The training split the mean-flow baseline averages: --mean-flow-from, else the dataset's sibling "train".
std::string mean_flow_source(const EvalArgs& a) {
  if (!a.mean_flow_from.empty()) return a.mean_flow_from;
  const fs::path sibling = fs::path(a.dataset).lexically_normal().parent_path() / "train";
  std::error_code ec;
  if (fs::path(a.dataset).lexically_normal().filename() != "train" && fs::is_directory(sibling, ec)) {
    return sibling.string();
  }
  throw CLI::ValidationError("--baseline", "mean-flow needs the training split: give --mean-flow-from DIR");
}

// FNV-1a of a model file: a journal is continued only with the very models it was started with.
std::string file_fingerprint(const std::string& path) {
  std::uint64_t h = 1469598103934665603ull;
  for (const std::uint8_t b : io::read_file_bytes(path)) h = (h ^ b) * 1099511628211ull;
  return fmt::format("{:016x}", h);
}

// What a journal must agree on to be continued: the pairs, the methods and every option that changes a score.
nlohmann::json journal_header(const EvalArgs& a, const std::vector<std::string>& files,
                              const std::vector<Method>& methods, const data::GroundRemovalOptions& ground,
                              const GlobalOptions& global) {
  nlohmann::json names = nlohmann::json::array();
  for (const Method& m : methods) names.push_back(m.name);
  nlohmann::json models = nlohmann::json::array();
  for (const std::string& m : a.models) models.push_back({m, file_fingerprint(m)});
  const auto& c = a.refine_settings.clusters;
  const auto& t = a.refine_settings.tto;
  const auto& r = a.refine_settings.rigid;
  return {{"files", files},
          {"methods", names},
          {"models", models},
          {"options",
           {{"protocol", a.protocol},
            {"num_points", a.num_points},
            {"sampling", a.sampling},
            {"batch_size", a.batch_size},
            {"seed", a.seed},
            {"ground", data::to_string(ground.method)},
            {"height_threshold", a.height_threshold},
            {"moving_threshold", a.moving_threshold},
            {"max_range", a.max_range},
            {"fov", a.fov},
            {"gate_threshold", a.gate_threshold},
            {"passes", a.passes},
            {"features", a.features},
            {"icp_metric", a.icp_metric},
            {"icp_voxel", a.icp_voxel},
            {"drop_non_finite", a.drop_non_finite},
            {"threads", global.threads},
            {"nsfp_iterations", a.nsfp.max_iterations},
            {"tto", {t.steps, t.lr, t.batch_size}},
            {"clusters",
             {c.search_radius, c.cluster_radius, c.min_cluster_points, c.icp_ratio,
              registration::to_string(c.icp.metric), c.min_estimated_motion, c.max_extent, c.min_constraint}},
            {"rigid", {r.surface_distance, r.flow_distance}}}}};
}

void run_eval(const EvalArgs& a, const GlobalOptions& global) {
  if (a.models.empty() && a.baselines.empty()) {
    throw CLI::ValidationError("--model", "give a model (--model) and/or a baseline (--baseline zero|icp|...)");
  }
  std::vector<std::string> files = eval::list_pair_files(a.dataset);
  if (a.limit > 0 && static_cast<std::int64_t>(files.size()) > a.limit) files.resize(static_cast<std::size_t>(a.limit));
  const data::GroundRemovalOptions ground = ground_options(a, files.front());
  infer::InferenceOptions inference;
  inference.protocol = infer::parse_protocol(a.protocol, "--protocol");
  inference.num_points = a.num_points;
  inference.sampling = infer::parse_sampling(a.sampling, "--sampling");
  inference.batch_size = a.batch_size;
  inference.seed = a.seed;
  inference.ground = ground;
  inference.max_range_m = a.max_range;
  inference.fov_deg = a.fov;
  inference.gate_threshold = a.gate_threshold;
  inference.passes = a.passes;
  inference.features = data::parse_input_features(a.features, "--features");
  inference.device = checked_device(global);
  inference.ego.icp.metric = registration::parse_icp_metric(a.icp_metric, "--icp-metric");
  inference.ego.icp.voxel_size = a.icp_voxel;
  nn::configure_allocator();

  std::vector<Stage> stages;
  std::vector<Method> methods;
  struct ModelVariant {
    std::size_t method;
    nn::FlowNet3D model;
    infer::InferenceOptions options;
  };
  std::vector<ModelVariant> variants;  // for the refinements that fine-tune the network
  const auto add = [&](std::string name, std::string kind, eval::Predictor predictor) {
    stages.push_back({std::move(predictor)});
    methods.push_back({std::move(name), std::move(kind), stages.size() - 1, std::nullopt});
  };
  for (const std::string& path : a.models) {
    nn::FlowNet3D model = nn::load_model(path);
    if (model->options().sa1().npoint() > a.num_points) {
      throw CLI::ValidationError("--num-points", fmt::format("{} is below the model's sa1.npoint ({}) for {}",
                                                             a.num_points, model->options().sa1().npoint(), path));
    }
    check_gate_threshold(a.gate_threshold, &model, path);
    const std::vector<std::string> egos = a.ego_motions.empty() ? std::vector<std::string>{"none"} : a.ego_motions;
    for (const std::string& ego : egos) {
      infer::InferenceOptions options = inference;
      options.ego.source = registration::parse_ego_motion(ego, "--ego-motion");
      add(ego == "none" ? path : path + " [ego " + ego + "]", "model", eval::model_predictor(model, options));
      variants.push_back({methods.size() - 1, model, options});
    }
  }
  for (const std::string& b : a.baselines) {
    if (b == "zero") {
      add("zero flow", "zero", eval::zero_flow_predictor(ground));
    } else if (b == "icp") {
      add("ICP rigid", "icp", eval::icp_predictor(ground, inference.ego.icp));
    } else if (b == "mean-flow") {
      const std::string from = mean_flow_source(a);
      const Eigen::Vector3f mean = eval::mean_flow(eval::list_pair_files(from), ground);
      add(fmt::format("mean flow of {}", short_name(from)), "mean-flow", eval::constant_flow_predictor(ground, mean));
    } else if (b == "nsfp") {
      add("NSFP", "nsfp", eval::nsfp_predictor(ground, a.nsfp));
    } else if (b == "oracle-translation") {
      add("oracle translation (labels)", "oracle-translation", eval::oracle_translation_predictor(ground));
    } else {
      add("oracle rigid (labels)", "oracle-rigid", eval::oracle_rigid_predictor(ground, a.moving_threshold));
    }
  }
  // Every method under every refinement asked for; "none" keeps the method as it is. tto fine-tunes a network,
  // so it refines the models only; tto and tto+clusters share one fine-tuning per pair.
  for (const std::string& r : a.refinements) {
    if (infer::uses_test_time(infer::parse_refinement(r, "--refine")) && a.models.empty()) {
      throw CLI::ValidationError("--refine", r + " fine-tunes a network: give a --model");
    }
  }
  if (!a.refinements.empty()) {
    std::vector<Method> refined;
    std::vector<std::optional<std::size_t>> tto_stage(methods.size());
    for (std::size_t i = 0; i < methods.size(); ++i) {
      const Method& m = methods[i];
      for (const std::string& r : a.refinements) {
        infer::RefineOptions refine;
        refine.method = infer::parse_refinement(r, "--refine");
        refine.tto = a.refine_settings.tto;
        refine.clusters = a.refine_settings.clusters;
        refine.rigid = a.refine_settings.rigid;
        const std::string name = m.name + " [refine " + r + "]";
        const std::optional<infer::RefineOptions> after =
            infer::refines_flow(refine.method) ? std::optional<infer::RefineOptions>(refine) : std::nullopt;
        if (!infer::uses_test_time(refine.method)) {
          refined.push_back({refine.method == infer::Refinement::kNone ? m.name : name, m.kind, m.stage, after});
          continue;
        }
        const auto variant =
            std::find_if(variants.begin(), variants.end(), [&](const ModelVariant& v) { return v.method == i; });
        if (variant == variants.end()) continue;  // a baseline: nothing to fine-tune
        if (!tto_stage[i]) {
          stages.push_back(
              {[model = variant->model, options = variant->options, tto = refine.tto](const core::FramePair& pair) {
                return infer::predict_flow_test_time(model, pair, options, tto);
              }});
          tto_stage[i] = stages.size() - 1;
        }
        refined.push_back({name, m.kind, *tto_stage[i], after});
      }
    }
    methods = std::move(refined);
  }
  eval::EvalOptions options;
  options.moving_threshold = a.moving_threshold;
  options.drop_non_finite = a.drop_non_finite;

  nlohmann::json out = {{"dataset", a.dataset},
                        {"pairs", files.size()},
                        {"protocol", a.protocol},
                        {"num_points", a.num_points},
                        {"ground", data::to_string(ground.method)},
                        {"moving_threshold", a.moving_threshold},
                        {"methods", nlohmann::json::array()}};
  out["ego_motion"] = a.ego_motions.empty() ? std::vector<std::string>{"none"} : a.ego_motions;
  out["icp_metric"] = a.icp_metric;
  out["icp_voxel"] = a.icp_voxel;
  out["refine"] = a.refinements.empty() ? std::vector<std::string>{"none"} : a.refinements;

  // Pair by pair: each file is read once, each stage predicts once, and every method is scored on it. With a
  // journal, the pairs it already holds are taken from it and each new pair is added to it once scored.
  std::optional<eval::EvalJournal> journal;
  if (!a.journal.empty()) journal.emplace(a.journal, journal_header(a, files, methods, ground, global));
  std::vector<std::vector<eval::SceneResult>> scenes(methods.size());
  std::vector<double> seconds(methods.size(), 0.0);
  io::ReadOptions read;
  read.drop_non_finite = options.drop_non_finite;
  ProgressDisplay progress(fmt::format("eval {} methods", methods.size()), global);
  for (std::size_t f = 0; f < files.size(); ++f) {
    eval::JournalRecord record;
    if (journal && f < journal->records().size()) {
      record = journal->records()[f];
    } else {
      record.file = files[f];
      const core::FramePair pair = io::read_pair(files[f], read);
      if (!pair.flow) throw core::FileError(files[f], "has no ground-truth flow to evaluate against");
      const std::string scene = fs::path(files[f]).filename().string();
      std::vector<std::optional<infer::FlowPrediction>> made(stages.size());
      std::vector<double> made_seconds(stages.size(), 0.0);
      for (std::size_t j = 0; j < methods.size(); ++j) {
        const Method& m = methods[j];
        try {
          if (!made[m.stage]) {
            const auto start = std::chrono::steady_clock::now();
            made[m.stage] = stages[m.stage].predictor(pair);
            made_seconds[m.stage] = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
          }
          double spent = made_seconds[m.stage];
          if (!m.refine) {
            record.scenes.push_back(eval::evaluate_pair(pair, *made[m.stage], options, scene));
          } else {
            infer::FlowPrediction p = *made[m.stage];
            const auto start = std::chrono::steady_clock::now();
            infer::refine_prediction(pair, p, ground, *m.refine);
            spent += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
            record.scenes.push_back(eval::evaluate_pair(pair, p, options, scene));
          }
          record.seconds.push_back(spent);
        } catch (const core::FileError&) {
          throw;
        } catch (const core::Error& e) {
          throw core::FileError(files[f], e.what());
        }
      }
      if (journal) journal->append(record);
    }
    for (std::size_t j = 0; j < methods.size(); ++j) {
      scenes[j].push_back(std::move(record.scenes[j]));
      seconds[j] += record.seconds[j];
    }
    progress.callback()(static_cast<std::int64_t>(f + 1), static_cast<std::int64_t>(files.size()));
  }
  progress.finish();
  std::vector<eval::EvalResult> results;
  std::vector<double> seconds_per_pair;
  for (std::size_t j = 0; j < methods.size(); ++j) {
    results.push_back(eval::summarise(std::move(scenes[j])));
    seconds_per_pair.push_back(seconds[j] / static_cast<double>(files.size()));
    nlohmann::json j_out = results.back().to_json(a.per_scene || !a.json.empty());
    j_out["name"] = methods[j].name;
    j_out["kind"] = methods[j].kind;
    j_out["seconds_per_pair"] = seconds_per_pair.back();
    out["methods"].push_back(j_out);
  }

  fmt::print("{}: {} pairs, protocol {} (N = {}), ground {}, moving threshold {} m\n", a.dataset, files.size(),
             a.protocol, a.num_points, data::to_string(ground.method), a.moving_threshold);
  fmt::print("{:<36} {:<7} {:>9}  {:>8} {:>9} {:>8} {:>8}   {:>6}  {:>8} {:>9} {:>8} {:>8}\n", "", "", "per point",
             "EPE3D m", "ACC.05 %", "ACC.1 %", "Out. %", "scenes", "EPE3D m", "ACC.05 %", "ACC.1 %", "Out. %");
  for (std::size_t i = 0; i < methods.size(); ++i) {
    const eval::EvalResult& r = results[i];
    const std::string name = methods[i].kind == "model" ? short_name(methods[i].name) : methods[i].name;
    print_row(name, "all", r.all);
    if (r.split_scenes > 0) {
      print_row("", "moving", r.moving);
      print_row("", "static", r.statics);
    }
  }
  print_three_way(methods, results, seconds_per_pair, options.three_way);
  if (a.by_object_motion) print_by_object_motion(methods, results);
  if (a.per_scene) {
    for (std::size_t i = 0; i < methods.size(); ++i) {
      for (const auto& s : results[i].scenes) {
        fmt::print("{:<36} {:<24} {:>7} points  EPE3D {:.4f}  ACC(0.05) {}%  moving EPE3D {:.4f} ({} points)\n",
                   short_name(methods[i].name), s.name, s.all.count, s.all.epe(), percent(s.all.acc_strict_rate()),
                   s.moving.epe(), s.moving.count);
      }
    }
  }
  if (!a.json.empty()) {
    const std::string text = out.dump(2) + "\n";
    io::write_file_atomically(a.json, std::vector<std::uint8_t>(text.begin(), text.end()));
    fmt::print("wrote {}\n", a.json);
  }
}

}  // namespace

void add_eval_command(CLI::App& app, const GlobalOptions& global) {
  auto* cmd = app.add_subcommand("eval", "Scene-flow metrics of models and baselines over a labeled dataset");
  auto a = std::make_shared<EvalArgs>();
  cmd->add_option("dataset", a->dataset,
                  "Folder of labeled .npz pair files (or a nuscenes-like split with ground_truth/ folders)")
      ->required();
  cmd->add_option("--model,-m", a->models, "Model file to evaluate (repeatable)")->check(CLI::ExistingFile);
  cmd->add_option("--baseline", a->baselines,
                  "Baseline to include (repeatable): zero (zero flow), icp (rigid ICP), nsfp (Neural Scene Flow "
                  "Prior fitted to each pair), mean-flow (the training split's mean flow as a constant), "
                  "oracle-translation (each scene's own mean flow; uses labels), "
                  "oracle-rigid (the rigid motion fitted to the static points' flow; uses labels)")
      ->check(CLI::IsMember({"zero", "icp", "nsfp", "mean-flow", "oracle-translation", "oracle-rigid"}));
  cmd->add_option("--nsfp-iterations", a->nsfp.max_iterations,
                  "Most Adam steps of --baseline nsfp per pair (it stops earlier once the loss has not improved "
                  "by 1e-4 for 100 steps)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--mean-flow-from", a->mean_flow_from,
                  "Labeled training split whose mean flow --baseline mean-flow uses (default: the dataset's "
                  "sibling folder train/)");
  cmd->add_option("--ego-motion", a->ego_motions,
                  "Ego-motion compensation before each model (repeatable, each scored): none (the paper's setting), "
                  "icp (ICP of the non-ground points), poses (the poses stored in the pair files)")
      ->check(CLI::IsMember({"none", "icp", "poses"}));
  add_icp_metric_option(cmd, a->icp_metric);
  add_icp_voxel_option(cmd, a->icp_voxel);
  cmd->add_option(
         "--refine", a->refinements,
         "Per-pair refinement after each model and baseline (repeatable, each scored): none, clusters "
         "(one rigid motion per Euclidean cluster of the non-ground points: the fit to the flow, or ICP of "
         "the cluster into frame 2 where that explains it better), tto (models only: a copy of the network "
         "fine-tuned on the pair by the paper's self-supervised losses), tto+clusters, rigid (the ego motion, or "
         "without one the sensor's motion read off the flow by registering frame 1 onto frame 1 moved by it, "
         "given to the points whose flow agrees; then the clusters' ego motion), rigid+clusters")
      ->check(CLI::IsMember({"none", "clusters", "tto", "tto+clusters", "rigid", "rigid+clusters"}));
  add_refinement_options(cmd, a->refine_settings);
  cmd->add_option(
         "--protocol", a->protocol,
         "chunks (the paper's consecutive N-point windows, tail dropped), interpolate (full resolution: "
         "subsample, predict, interpolate), chunks-all (windows covering every point) or patches (local N-point "
         "patches, for models trained with sampling: patch)")
      ->check(CLI::IsMember({"chunks", "interpolate", "chunks-all", "patches"}))
      ->capture_default_str();
  cmd->add_option("--num-points", a->num_points, "Points per frame the network sees (match the training N)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--sampling", a->sampling, "Subsampling for --protocol interpolate: fps or random")
      ->check(CLI::IsMember({"fps", "random"}))
      ->capture_default_str();
  cmd->add_option("--batch-size", a->batch_size, "Windows per forward pass")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--ground", a->ground,
                  "Ground removal: auto (the stored mask when there is one, else none), labels, height, ransac, none")
      ->check(CLI::IsMember({"auto", "labels", "height", "ransac", "none"}))
      ->capture_default_str();
  cmd->add_option("--height-threshold", a->height_threshold, "Ground height (m) for --ground height")
      ->capture_default_str();
  cmd->add_option("--moving-threshold", a->moving_threshold,
                  "Moving/static split without \"moving\" labels: flow this far (m) from the fitted ego motion")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  add_network_domain_options(cmd, a->max_range, a->fov);
  add_gate_threshold_option(cmd, a->gate_threshold);
  add_passes_option(cmd, a->passes);
  add_features_option(cmd, a->features);
  cmd->add_option("--json", a->json, "Write every number (with per-scene results) to this JSON file");
  cmd->add_option("--journal", a->journal,
                  "Write each pair's scores to this file as soon as they are made; the same command run again "
                  "continues an interrupted run, scoring only the pairs the file lacks");
  cmd->add_flag("--per-scene", a->per_scene, "Also print one line per scene");
  cmd->add_flag("--by-object-motion", a->by_object_motion,
                "Also print the moving points' EPE3D by how far their object moved beyond the ego motion (the "
                "--json file always has it)");
  cmd->add_option("--limit", a->limit, "Evaluate only the first N pairs")->check(CLI::PositiveNumber);
  cmd->add_option("--seed", a->seed, "Seed of random sampling (--sampling random)")->capture_default_str();
  cmd->add_flag("--drop-non-finite", a->drop_non_finite, "Drop NaN/Inf points instead of rejecting the file");
  cmd->callback([a, &global] { run_eval(*a, global); });
}

}  // namespace sceneflow::cli
