// `sceneflow eval`: the standard scene-flow metrics of a model (and of the zero-flow and ICP baselines) over a
// labeled dataset, per point and per scene, all / moving / static points, three-way EPE; a table and optionally JSON.

#include <fmt/core.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "commands.hpp"
#include "sceneflow/core/error.hpp"
#include "sceneflow/eval/evaluate.hpp"
#include "sceneflow/eval/journal.hpp"
#include "sceneflow/infer/deskew.hpp"
#include "sceneflow/infer/pipeline.hpp"
#include "sceneflow/io/atomic_file.hpp"
#include "sceneflow/io/pair_file.hpp"
#include "sceneflow/io/poses.hpp"
#include "sceneflow/nn/allocator.hpp"
#include "sceneflow/nn/model_file.hpp"
#include "sceneflow/registration/odometry.hpp"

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
  double icp_search = registration::TranslationSearchOptions{}.radius;
  std::vector<std::string> refinements;
  infer::RefineOptions refine_settings;  // --tto-*, --cluster-search
  infer::NsfpOptions nsfp;
  double max_range = 0.0;
  double fov = 360.0;
  double gate_threshold = 0.0;
  std::string network_scope = "everywhere";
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
  std::int64_t first = 0;  // --first: the first pair scored (of a log, or of the sorted pair files)
  std::string format;  // --format: read the dataset as a driving log of this layout
  std::string scene;
  std::int64_t stride = 1;
  bool label_free = false;
  bool cycle = false;
  float cap = 1.0f;
  std::string deskew = "auto";
  bool deskew_flow = false;
  double sweep_rate = 10.0;
  bool odometry_wanted = false;  // derived: --ego-motion odometry or --baseline odometry
  registration::OdometryOptions odometry;
};

// The pairs eval scores: the pair files of a dataset folder, or the consecutive sweeps of driving logs (every
// --stride-th pair), cut to --limit.
struct PairSource {
  std::vector<std::string> files;
  std::vector<NamedLog> logs;
  std::vector<std::pair<std::size_t, std::int64_t>> log_pairs;  // (log, pair index)
  // Per log, the sequence odometry's world-from-sensor pose of each sweep (up to the last one scored), when it
  // was run: then every pair's ego motion is the odometry's, replacing the log's poses.
  std::vector<std::vector<Eigen::Matrix4d>> odometry;

  std::size_t size() const { return logs.empty() ? files.size() : log_pairs.size(); }
  core::FramePair read(std::size_t i, const io::ReadOptions& options) const {
    if (logs.empty()) return io::read_pair(files[i], options);
    const auto [l, k] = log_pairs[i];
    core::FramePair pair = logs[l].log.pair(k);
    if (!odometry.empty()) {
      const auto& poses = odometry[l];
      pair.ego_motion = io::relative_motion(poses[static_cast<std::size_t>(k)], poses[static_cast<std::size_t>(k + 1)]);
    }
    return pair;
  }
  // The scene's name in tables: the pair file's name, or the log's first sweep of the pair.
  std::string name(std::size_t i) const {
    if (logs.empty()) return fs::path(files[i]).filename().string();
    const NamedLog& l = logs[log_pairs[i].first];
    const std::string sweep = l.log.sweeps()[static_cast<std::size_t>(log_pairs[i].second)].name;
    return l.name.empty() ? sweep : l.name + "/" + sweep;
  }
  // What errors and the journal name it by.
  std::string id(std::size_t i) const {
    if (logs.empty()) return files[i];
    return logs[log_pairs[i].first].log.sweeps()[static_cast<std::size_t>(log_pairs[i].second)].path;
  }
};

// Runs the sequence odometry over every log of `source` up to its last scored sweep.
void run_odometry(PairSource& source, const registration::OdometryOptions& o, const std::string& deskew,
                  const GlobalOptions& global) {
  for (std::size_t l = 0; l < source.logs.size(); ++l) {
    std::int64_t last = 0;
    for (const auto& [which, k] : source.log_pairs) {
      if (which == l) last = std::max(last, k + 1);
    }
    source.odometry.push_back(log_odometry(source.logs[l], o, deskew, last + 1, global));
  }
}

PairSource open_pairs(const EvalArgs& a, const io::ReadOptions& read) {
  PairSource source;
  if (auto logs = open_logs(a.dataset, a.format, a.scene, read)) {
    source.logs = std::move(*logs);
    for (std::size_t l = 0; l < source.logs.size(); ++l) {
      for (std::int64_t i = a.first; i < source.logs[l].log.num_pairs(); i += a.stride) source.log_pairs.emplace_back(l, i);
    }
    if (a.limit > 0 && static_cast<std::int64_t>(source.log_pairs.size()) > a.limit) {
      source.log_pairs.resize(static_cast<std::size_t>(a.limit));
    }
    if (source.log_pairs.empty() && a.first > 0) {
      throw CLI::ValidationError("--first", std::to_string(a.first) + " is past the last pair of " + a.dataset);
    }
    return source;
  }
  if (!a.format.empty()) throw CLI::ValidationError("--format", "applies to a log folder, not to " + a.dataset);
  if (a.odometry_wanted) {
    throw CLI::ValidationError("--ego-motion", "odometry runs over a driving log's sweeps, not over pair files");
  }
  std::vector<std::string> files = eval::list_pair_files(a.dataset);
  for (auto i = static_cast<std::size_t>(a.first); i < files.size(); i += static_cast<std::size_t>(a.stride)) {
    source.files.push_back(files[i]);
  }
  if (a.limit > 0 && static_cast<std::int64_t>(source.files.size()) > a.limit) {
    source.files.resize(static_cast<std::size_t>(a.limit));
  }
  if (source.files.empty() && a.first > 0) {
    throw CLI::ValidationError("--first", std::to_string(a.first) + " is past the last pair file of " + a.dataset);
  }
  return source;
}

// "run/model-last.pt": the run folder tells apart models of the same file name.
std::string short_name(const std::string& path) {
  const fs::path p(path);
  return p.has_parent_path() ? (p.parent_path().filename() / p.filename()).string() : p.filename().string();
}

// A prediction made once per pair and shared by every method that starts from it: a model under one ego
// motion, the same network fine-tuned on the pair (tto), a baseline.
struct Stage {
  eval::Predictor predictor;
  // --deskew-flow: the ego motion the stage deskews its pairs by (none: the stage knows no sensor motion, and
  // sees the sweeps as recorded).
  registration::EgoMotion deskew_by = registration::EgoMotion::kNone;
};

// A scored method: a stage's prediction, optionally refined by the rigid and clusters steps. Its time per pair is the
// stage's plus the refinement's, as if it had run alone.
struct Method {
  std::string name;
  std::string kind;
  std::size_t stage = 0;
  std::optional<infer::RefineOptions> refine;
};

// The name a table shows for a method, and the width that fits every method's (at least `minimum`).
std::string display_name(const Method& m) { return m.kind == "model" ? short_name(m.name) : m.name; }

std::size_t name_width(const std::vector<Method>& methods, std::size_t minimum) {
  std::size_t width = minimum;
  for (const Method& m : methods) width = std::max(width, display_name(m).size() + 1);
  return width;
}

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
  const std::size_t w = name_width(methods, 40);
  fmt::print("{:<{}} {:>8} {:>8} {:>8} {:>8}   {:>8} {:>8}   {:>9} {:>9} {:>9} {:>9} {:>8}\n", "", w, "3-way", "FD", "FS",
             "BS", "close", "close FD", "FD pts", "FS pts", "BS pts", "BD pts", "s/pair");
  for (std::size_t i = 0; i < methods.size(); ++i) {
    const eval::EvalResult& r = results[i];
    if (r.three_way_scenes == 0) continue;
    const eval::ThreeWaySums& f = r.three_way.full;
    const std::string name = methods[i].kind == "model" ? short_name(methods[i].name) : methods[i].name;
    fmt::print("{:<{}} {:>8} {:>8} {:>8} {:>8}   {:>8} {:>8}   {:>9} {:>9} {:>9} {:>9} {:>8.3f}\n", name, w,
               three_way_or_dash(f), epe_or_dash(f.foreground_dynamic), epe_or_dash(f.foreground_static),
               epe_or_dash(f.background_static), three_way_or_dash(r.three_way.close),
               epe_or_dash(r.three_way.close.foreground_dynamic), f.foreground_dynamic.count, f.foreground_static.count,
               f.background_static.count, f.background_dynamic.count, seconds_per_pair[i]);
  }
}

std::string value_or_dash(double v) { return std::isnan(v) ? "-" : fmt::format("{:.4f}", v); }

// The 2024 Argoverse 2 challenge's bucketed normalized EPE per meta-class, and the per-class three-way split, of
// every method whose pairs carry per-point classes; says so when none does.
void print_bucketed(const std::vector<Method>& methods, const std::vector<eval::EvalResult>& results,
                    const eval::BucketedOptions& o) {
  bool any = false;
  for (const auto& r : results) any = any || r.bucketed_scenes > 0;
  if (!any) {
    fmt::print("bucketed normalized EPE: not computed, the pairs carry no per-point classes (av2_category or class)\n");
    return;
  }
  const auto& classes = eval::kMetaClasses;
  const auto label = [&](std::size_t i) { return display_name(methods[i]); };
  const std::size_t w = name_width(methods, 40);
  fmt::print(
      "bucketed normalized EPE (2024 Argoverse 2 challenge): |x|, |y| < {} m; speed buckets of {} m per 0.1 s up to "
      "{} and one above; dynamic = mean over the buckets of (mean error / mean speed), static = EPE (m) below {} m "
      "per 0.1 s; 'mean dyn' averages the four foreground classes\n",
      o.range, o.bucket_width, o.max_speed, o.bucket_width);
  fmt::print("{:<{}} {:>9} |", "", w, "mean dyn");
  for (std::size_t c = 1; c < classes.size(); ++c) fmt::print(" {:>14}", eval::to_string(classes[c]));
  fmt::print(" | static:");
  for (auto c : classes) fmt::print(" {:>14}", eval::to_string(c));
  fmt::print("\n");
  for (std::size_t i = 0; i < methods.size(); ++i) {
    const eval::EvalResult& r = results[i];
    if (r.bucketed_scenes == 0) continue;
    fmt::print("{:<{}} {:>9} |", label(i), w, value_or_dash(r.bucketed.mean_dynamic()));
    for (std::size_t c = 1; c < classes.size(); ++c) {
      fmt::print(" {:>14}", value_or_dash(r.bucketed.dynamic_normalized(classes[c])));
    }
    fmt::print(" |        ");
    for (auto c : classes) fmt::print(" {:>14}", value_or_dash(r.bucketed.static_epe(c)));
    fmt::print("\n");
  }
  fmt::print("per-class three-way EPE (m), dynamic at >= {} m per 0.1 s of own motion: dynamic / static\n",
             o.dynamic_speed);
  fmt::print("{:<{}}", "", w);
  for (auto c : classes) fmt::print(" {:>24}", eval::to_string(c));
  fmt::print("\n");
  for (std::size_t i = 0; i < methods.size(); ++i) {
    const eval::EvalResult& r = results[i];
    if (r.bucketed_scenes == 0) continue;
    fmt::print("{:<{}}", label(i), w);
    for (auto c : classes) {
      fmt::print(" {:>24}", fmt::format("{} / {}", value_or_dash(r.bucketed.three_way_epe(c, true)),
                                        value_or_dash(r.bucketed.three_way_epe(c, false))));
    }
    fmt::print("\n");
  }
  const auto first = std::find_if(results.begin(), results.end(),
                                  [](const eval::EvalResult& r) { return r.bucketed_scenes > 0; });
  fmt::print("{:<{}}", "points (dynamic) of the first", w);
  for (auto c : classes) {
    fmt::print(" {:>24}", fmt::format("{} ({})", first->bucketed.points(c), first->bucketed.dynamic_points(c)));
  }
  fmt::print("\n");
}

// The label-free measures (eval/label_free.hpp) of every method that has them, by range band.
void print_label_free(const std::vector<Method>& methods, const std::vector<eval::EvalResult>& results,
                      const std::vector<double>& seconds_per_pair, const eval::LabelFreeOptions& o) {
  bool any = false, cycle = false, statics = false;
  for (const auto& r : results) {
    any = any || r.label_free_scenes > 0;
    cycle = cycle || !r.label_free.cycle.empty();
    statics = statics || !r.label_free.static_consistency.empty();
  }
  if (!any) return;
  const auto& edges = o.range_edges;
  const auto band = [&](std::size_t k) {
    return k + 1 < edges.size() ? fmt::format("{}-{} m", edges[k], edges[k + 1]) : fmt::format(">= {} m", edges[k]);
  };
  fmt::print(
      "label-free measures (m, each point capped at {} m): next = distance from frame 1 moved by the flow to frame "
      "2's nearest non-ground point{}{}; by horizontal range\n",
      o.cap, cycle ? "; cycle = distance back to the start after the flow and the backward flow" : "",
      statics ? fmt::format("; static = distance from the odometry's motion on the points it brings within {} m of "
                            "frame 2",
                            o.static_distance)
              : "");
  const std::size_t w = name_width(methods, 40);
  fmt::print("{:<{}} {:>8}", "", w, "next");
  for (std::size_t k = 0; k < edges.size(); ++k) fmt::print(" {:>10}", band(k));
  if (cycle) fmt::print(" {:>8}", "cycle");
  if (statics) fmt::print(" {:>8} {:>10}", "static", "static pts");
  fmt::print(" {:>10} {:>8}\n", "points", "s/pair");
  for (std::size_t i = 0; i < methods.size(); ++i) {
    const eval::EvalResult& r = results[i];
    if (r.label_free_scenes == 0) continue;
    fmt::print("{:<{}} {:>8}", display_name(methods[i]), w, value_or_dash(r.label_free.next_sweep_total().mean()));
    for (const eval::DistanceSums& b : r.label_free.next_sweep) fmt::print(" {:>10}", value_or_dash(b.mean()));
    if (cycle) fmt::print(" {:>8}", value_or_dash(r.label_free.cycle_total().mean()));
    if (statics) {
      fmt::print(" {:>8} {:>10}", value_or_dash(r.label_free.static_total().mean()), r.label_free.static_total().count);
    }
    fmt::print(" {:>10} {:>8.3f}\n", r.label_free.next_sweep_total().count, seconds_per_pair[i]);
  }
}

// The ego motions' fit quality, and where the pairs carry poses, their error.
void print_ego_motion(const std::vector<Method>& methods, const std::vector<eval::EvalResult>& results,
                      const registration::FitQualityOptions& o) {
  bool any = false, errors = false;
  for (const auto& r : results) {
    any = any || r.ego_fit_scenes > 0;
    errors = errors || r.ego_error_scenes > 0;
  }
  if (!any) return;
  fmt::print("ego-motion fit: inliers = share of the registered points within {} m of frame 2; poor = below {:.0f} % "
             "inliers or a horizontal constraint below {}{}\n",
             o.inlier_distance, 100.0 * o.min_inlier_share, o.min_horizontal_constraint,
             errors ? fmt::format("; error = mean |T̂·p − T·p| over the scored points against the poses, wrong above {} m",
                                  eval::kWrongEgoMotion)
                    : "");
  const std::size_t w = name_width(methods, 40);
  fmt::print("{:<{}} {:>8} {:>10} {:>8}", "", w, "pairs", "inliers %", "poor");
  if (errors) fmt::print(" {:>9} {:>7} {:>15}", "error m", "wrong", "wrong and poor");
  fmt::print("\n");
  for (std::size_t i = 0; i < methods.size(); ++i) {
    const eval::EvalResult& r = results[i];
    if (r.ego_fit_scenes == 0) continue;
    fmt::print("{:<{}} {:>8} {:>10.1f} {:>8}", display_name(methods[i]), w, r.ego_fit_scenes,
               100.0 * r.ego_inlier_share, r.ego_poor);
    if (errors && r.ego_error_scenes > 0) {
      fmt::print(" {:>9.4f} {:>7} {:>15}", r.ego_error, r.ego_wrong, r.ego_wrong_flagged);
    }
    fmt::print("\n");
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

// "auto": the stored ground mask when the dataset has one (the paper's pre-processing), else RANSAC for a driving
// log (real sweeps, where the ground would dominate every measure) and none for pair files.
data::GroundRemovalOptions ground_options(const EvalArgs& a, const core::FramePair& first, bool log) {
  data::GroundRemovalOptions g;
  g.height_threshold = a.height_threshold;
  if (a.ground == "auto") {
    const bool labeled = first.labels.count("ground") > 0 && first.labels2.count("ground") > 0;
    g.method = labeled ? data::GroundRemoval::kLabels : log ? data::GroundRemoval::kRansac : data::GroundRemoval::kNone;
  } else if (a.ground == "map") {
    // The Argoverse 2 challenge's ground: the map raster's, which an Argoverse 2 log (or export) carries as labels.
    if (first.labels.count("ground") == 0 || first.labels2.count("ground") == 0) {
      throw CLI::ValidationError("--ground", "map: the data carries no map ground (an Argoverse 2 log needs its map/ "
                                             "folder with the ground-height raster)");
    }
    g.method = data::GroundRemoval::kLabels;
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

// The paper's metrics, per point and per scene, of every method: all points, and moving and static ones.
void print_table(const std::vector<Method>& methods, const std::vector<eval::EvalResult>& results) {
  fmt::print("{:<36} {:<7} {:>9}  {:>8} {:>9} {:>8} {:>8}   {:>6}  {:>8} {:>9} {:>8} {:>8}\n", "", "", "per point",
             "EPE3D m", "ACC.05 %", "ACC.1 %", "Out. %", "scenes", "EPE3D m", "ACC.05 %", "ACC.1 %", "Out. %");
  for (std::size_t i = 0; i < methods.size(); ++i) {
    const eval::EvalResult& r = results[i];
    print_row(methods[i].kind == "model" ? short_name(methods[i].name) : methods[i].name, "all", r.all);
    if (r.split_scenes > 0) {
      print_row("", "moving", r.moving);
      print_row("", "static", r.statics);
    }
  }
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
            {"icp_search", a.icp_search},
            {"drop_non_finite", a.drop_non_finite},
            {"threads", global.threads},
            {"nsfp_iterations", a.nsfp.max_iterations},
            {"tto", {t.steps, t.lr, t.batch_size}},
            {"clusters",
             {c.search_radius, c.cluster_radius, c.min_cluster_points, c.icp_ratio,
              registration::to_string(c.icp.metric), c.min_estimated_motion, c.max_extent, c.min_constraint, c.split_depth, c.nonrigid_extent}},
            {"rigid", {r.surface_distance, r.flow_distance}},
            {"odometry", {a.deskew, a.odometry.voxel_size, a.odometry.source_voxel, a.odometry.max_range}},
            {"deskew_flow", {a.deskew_flow, a.sweep_rate}},
            {"label_free", {a.label_free, a.cycle, a.cap}},
            {"stride", a.stride}}}};
}

void run_eval(const EvalArgs& a, const GlobalOptions& global) {
  if (a.models.empty() && a.baselines.empty()) {
    throw CLI::ValidationError("--model", "give a model (--model) and/or a baseline (--baseline zero|icp|...)");
  }
  io::ReadOptions read;
  read.drop_non_finite = a.drop_non_finite;
  PairSource source = open_pairs(a, read);
  if (a.odometry_wanted) run_odometry(source, a.odometry, a.deskew, global);
  if (source.size() == 0) throw core::FileError(a.dataset, "holds no pair of sweeps to evaluate");
  const data::GroundRemovalOptions ground = ground_options(a, source.read(0, read), !source.logs.empty());
  std::vector<std::string> files;
  for (std::size_t f = 0; f < source.size(); ++f) files.push_back(source.id(f));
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
  inference.ego.search.radius = a.icp_search;
  nn::configure_allocator();

  std::vector<Stage> stages;
  std::vector<Method> methods;
  struct ModelVariant {
    std::size_t method;
    nn::FlowNet3D model;
    infer::InferenceOptions options;
  };
  std::vector<ModelVariant> variants;  // for the refinements that fine-tune the network
  const auto add = [&](std::string name, std::string kind, eval::Predictor predictor,
                       registration::EgoMotion deskew_by = registration::EgoMotion::kNone) {
    stages.push_back({std::move(predictor), a.deskew_flow ? deskew_by : registration::EgoMotion::kNone});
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
      // The odometry's motion is handed to each pair as its poses' (PairSource::read).
      options.ego.source = registration::parse_ego_motion(ego == "odometry" ? "poses" : ego, "--ego-motion");
      add(ego == "none" ? path : path + " [ego " + ego + "]", "model", eval::model_predictor(model, options),
          options.ego.source);
      variants.push_back({methods.size() - 1, model, options});
    }
  }
  for (const std::string& b : a.baselines) {
    if (b == "zero") {
      add("zero flow", "zero", eval::zero_flow_predictor(ground));
    } else if (b == "icp") {
      add("ICP rigid", "icp", eval::icp_predictor(ground, inference.ego), registration::EgoMotion::kIcp);
    } else if (b == "mean-flow") {
      const std::string from = mean_flow_source(a);
      const Eigen::Vector3f mean = eval::mean_flow(eval::list_pair_files(from), ground);
      add(fmt::format("mean flow of {}", short_name(from)), "mean-flow", eval::constant_flow_predictor(ground, mean));
    } else if (b == "nsfp") {
      add("NSFP", "nsfp", eval::nsfp_predictor(ground, a.nsfp));
    } else if (b == "odometry") {
      registration::EgoMotionOptions ego;
      ego.source = registration::EgoMotion::kPoses;
      add(
          "odometry rigid", "odometry",
          [ground, ego](const core::FramePair& pair) { return infer::predict_rigid(pair, ground, ego); },
          registration::EgoMotion::kPoses);
    } else if (b == "stored") {
      add("stored estimate (est_flow)", "stored", eval::stored_flow_predictor(ground, "est_flow"));
    } else if (b == "oracle-translation") {
      add("oracle translation (labels)", "oracle-translation", eval::oracle_translation_predictor(ground),
          registration::EgoMotion::kPoses);
    } else {
      add("oracle rigid (labels)", "oracle-rigid", eval::oracle_rigid_predictor(ground, a.moving_threshold),
          registration::EgoMotion::kPoses);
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
               },
               stages[m.stage].deskew_by});
          tto_stage[i] = stages.size() - 1;
        }
        refined.push_back({name, m.kind, *tto_stage[i], after});
      }
    }
    methods = std::move(refined);
  }
  // --network-scope unexplained: each model under each clusters refinement runs as the library's pipeline, the
  // network only where the ego motion leaves a cluster unexplained (its stage depends on the refinement).
  if (infer::parse_network_scope(a.network_scope, "--network-scope") == infer::NetworkScope::kUnexplained) {
    if (a.models.empty()) throw CLI::ValidationError("--network-scope", "unexplained says where a network runs: give --model");
    std::vector<Method> scoped;
    for (Method& m : methods) {
      // A model's own stage was added with its method, so the variant's method index is its stage's.
      const auto variant = std::find_if(variants.begin(), variants.end(),
                                        [&](const ModelVariant& v) { return v.method == m.stage; });
      if (m.kind != "model" || variant == variants.end() || !m.refine || !infer::uses_clusters(m.refine->method) ||
          infer::uses_test_time(m.refine->method)) {
        scoped.push_back(std::move(m));
        continue;
      }
      auto model = std::make_shared<nn::FlowNet3D>(variant->model);
      auto pipeline = std::make_shared<const infer::Pipeline>(
          infer::PipelineOptions{variant->options, *m.refine, std::nullopt, infer::NetworkScope::kUnexplained},
          model.get());
      stages.push_back({[model, pipeline](const core::FramePair& pair) { return pipeline->run(pair); },
                        stages[m.stage].deskew_by});
      scoped.push_back({m.name + " [network unexplained]", m.kind, stages.size() - 1, std::nullopt});
    }
    methods = std::move(scoped);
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
  out["icp_search"] = a.icp_search;
  out["refine"] = a.refinements.empty() ? std::vector<std::string>{"none"} : a.refinements;
  out["deskew_flow"] = a.deskew_flow;

  // Pair by pair: each file is read once, each stage predicts once, and every method is scored on it. With a
  // journal, the pairs it already holds are taken from it and each new pair is added to it once scored.
  std::optional<eval::EvalJournal> journal;
  if (!a.journal.empty()) journal.emplace(a.journal, journal_header(a, files, methods, ground, global));
  std::vector<std::vector<eval::SceneResult>> scenes(methods.size());
  std::vector<double> seconds(methods.size(), 0.0);
  eval::LabelFreeOptions label_free;
  label_free.cap = a.cap;
  ProgressDisplay progress(fmt::format("eval {} methods", methods.size()), global);
  for (std::size_t f = 0; f < files.size(); ++f) {
    eval::JournalRecord record;
    if (journal && f < journal->records().size()) {
      record = journal->records()[f];
    } else {
      record.file = files[f];
      const core::FramePair pair = source.read(f, read);
      const bool labeled = pair.flow.has_value();
      const bool measure = a.label_free || a.cycle || !labeled;
      const std::string scene = source.name(f);
      // The label-free measures' target: frame 2's non-ground points, indexed once for every method; and the
      // pair run backwards for the cycle.
      // With --deskew-flow, p + f is a point at frame 2's mid-sweep instant, so the measures compare it with the
      // frames deskewed by one reference motion, the same for every method: the pair's poses (or odometry), else
      // ICP of the recorded frames. Each flow is re-based on the deskewed frame 1 (same end points).
      data::Indices keep2;
      std::optional<registration::PointIndex> next;
      std::optional<infer::DeskewedPair> reference;
      if (measure && a.deskew_flow) {
        registration::EgoMotionOptions ego = inference.ego;
        ego.source = pair.ego_motion ? registration::EgoMotion::kPoses : registration::EgoMotion::kIcp;
        reference = infer::deskew_pair(pair, *infer::deskew_motion(pair, ground, ego),
                                       infer::sweeps_per_pair(pair, a.sweep_rate));
      }
      const core::Points& measured1 = reference ? reference->pair.pos1 : pair.pos1;
      const core::Points& measured2 = reference ? reference->pair.pos2 : pair.pos2;
      if (measure) {
        keep2 = data::non_ground(pair.pos2, ground, data::ground_labels(pair.labels2));
        next.emplace(core::select_rows(measured2, keep2));
      }
      const std::optional<registration::RigidMotion> odometry_motion =
          source.odometry.empty() ? std::nullopt
                                  : std::optional(registration::RigidMotion::from_matrix(*pair.ego_motion));
      const std::optional<core::FramePair> reversed =
          a.cycle ? std::optional<core::FramePair>(eval::reversed_pair(pair)) : std::nullopt;
      std::vector<std::optional<infer::FlowPrediction>> made(stages.size()), made_back(stages.size());
      std::vector<double> made_seconds(stages.size(), 0.0);
      // --deskew-flow: the pair (and the reversed one) deskewed once per ego-motion source, lazily, with the
      // time that took (counted in the forward pair's methods).
      struct Deskewed {
        infer::DeskewedPair pair;
        double seconds = 0;
      };
      std::map<registration::EgoMotion, Deskewed> deskewed, deskewed_back;
      const auto deskewed_for = [&](const Stage& stage, const core::FramePair& base,
                                    std::map<registration::EgoMotion, Deskewed>& cache) -> const Deskewed* {
        if (stage.deskew_by == registration::EgoMotion::kNone) return nullptr;
        auto it = cache.find(stage.deskew_by);
        if (it == cache.end()) {
          const auto start = std::chrono::steady_clock::now();
          registration::EgoMotionOptions ego = inference.ego;
          ego.source = stage.deskew_by;
          const registration::RigidMotion motion = *infer::deskew_motion(base, ground, ego);
          infer::DeskewedPair d = infer::deskew_pair(base, motion, infer::sweeps_per_pair(base, a.sweep_rate));
          const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
          it = cache.emplace(stage.deskew_by, Deskewed{std::move(d), seconds}).first;
        }
        return &it->second;
      };
      for (std::size_t j = 0; j < methods.size(); ++j) {
        const Method& m = methods[j];
        try {
          const Stage& stage = stages[m.stage];
          const Deskewed* skew = deskewed_for(stage, pair, deskewed);
          const core::FramePair& input = skew ? skew->pair.pair : pair;  // what the stage and the refinement see
          if (!made[m.stage]) {
            const auto start = std::chrono::steady_clock::now();
            made[m.stage] = stage.predictor(input);
            made_seconds[m.stage] = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
          }
          double spent = made_seconds[m.stage] + (skew ? skew->seconds : 0.0);
          infer::FlowPrediction p = *made[m.stage];
          if (m.refine) {
            const auto start = std::chrono::steady_clock::now();
            infer::refine_prediction(input, p, ground, *m.refine);
            spent += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
          }
          if (skew) infer::undo_deskew(pair, skew->pair, p);
          eval::SceneResult result;
          if (labeled) {
            result = eval::evaluate_pair(pair, p, options, scene);
          } else {
            result.name = scene;
            // A log's poses (or the odometry's, which replace them) are no ground truth: the fit only.
            result.ego = eval::check_ego_motion(pair, p, {}, options.ego_fit, false);
          }
          if (measure) {
            std::vector<std::uint8_t> scored(p.predicted.size());
            for (std::size_t i = 0; i < scored.size(); ++i) scored[i] = p.predicted[i] && !p.ground[i];
            std::optional<core::Points> backward;
            if (reversed) {
              const Deskewed* skew_back = deskewed_for(stage, *reversed, deskewed_back);
              const core::FramePair& input_back = skew_back ? skew_back->pair.pair : *reversed;
              if (!made_back[m.stage]) made_back[m.stage] = stage.predictor(input_back);
              infer::FlowPrediction b = *made_back[m.stage];
              if (m.refine) infer::refine_prediction(input_back, b, ground, *m.refine);
              if (skew_back) infer::undo_deskew(*reversed, skew_back->pair, b);
              backward = core::select_rows((b.flow + pair.pos2 - measured2).eval(), keep2);
            }
            result.label_free =
                eval::label_free_sums(measured1, (p.flow + pair.pos1 - measured1).eval(), scored, *next,
                                      backward ? &*backward : nullptr, odometry_motion ? &*odometry_motion : nullptr,
                                      label_free);
          }
          record.scenes.push_back(std::move(result));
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
  std::int64_t labeled_points = 0;
  for (const auto& r : results) labeled_points += r.all.per_point.count;
  if (labeled_points > 0) {
    print_table(methods, results);
    print_three_way(methods, results, seconds_per_pair, options.three_way);
    print_bucketed(methods, results, options.bucketed);
  } else {
    fmt::print("no ground-truth flow: label-free measures only\n");
  }
  print_label_free(methods, results, seconds_per_pair, label_free);
  print_ego_motion(methods, results, options.ego_fit);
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
  auto* cmd = app.add_subcommand(
      "eval", "Scene-flow metrics of models and baselines over a dataset or a driving log (label-free without labels)");
  auto a = std::make_shared<EvalArgs>();
  cmd->add_option("dataset", a->dataset,
                  "Folder of .npz pair files (or a nuscenes-like split with ground_truth/ folders), or a driving log "
                  "(Argoverse 2, nuScenes, KITTI, or a folder of sweeps with --format sweeps); pairs without ground "
                  "truth get the label-free measures")
      ->required();
  cmd->add_option("--model,-m", a->models, "Model file to evaluate (repeatable)")->check(CLI::ExistingFile);
  cmd->add_option("--baseline", a->baselines,
                  "Baseline to include (repeatable): zero (zero flow), icp (rigid ICP), nsfp (Neural Scene Flow "
                  "Prior fitted to each pair), mean-flow (the training split's mean flow as a constant), "
                  "oracle-translation (each scene's own mean flow; uses labels), "
                  "oracle-rigid (the rigid motion fitted to the static points' flow; uses labels), stored (the "
                  "estimate another method stored in the pair file: est_flow of the Argoverse 2 exports of "
                  "ZeroFlow / ICP-Flow), odometry (the motion of a driving log's sequence odometry, as with "
                  "--ego-motion odometry)")
      ->check(CLI::IsMember({"zero", "icp", "nsfp", "mean-flow", "oracle-translation", "oracle-rigid", "stored", "odometry"}));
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
                  "icp (ICP of the non-ground points), poses (the poses stored in the pair files), odometry (a "
                  "driving log's sequence odometry: each sweep registered onto a local map of the sweeps before it)")
      ->check(CLI::IsMember({"none", "icp", "poses", "odometry"}));
  add_odometry_options(cmd, a->deskew, a->odometry);
  add_deskew_flow_options(cmd, a->deskew_flow, a->sweep_rate);
  add_icp_metric_option(cmd, a->icp_metric);
  add_icp_voxel_option(cmd, a->icp_voxel);
  add_icp_search_option(cmd, a->icp_search);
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
         "chunks (the paper's KITTI protocol and this command's default: the authors' consecutive N-point "
         "windows, tail dropped), interpolate (infer's default; full resolution: subsample, predict, "
         "interpolate), chunks-all (windows covering every point) or patches (local N-point patches, for models "
         "trained with sampling: patch)")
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
                  "Ground removal: auto (the stored mask when there is one, else ransac for a driving log and none "
                  "for pair files), labels, map (Argoverse 2: the map raster's ground, points within 0.3 m of its "
                  "height, as the challenge defines it), height, ransac, none")
      ->check(CLI::IsMember({"auto", "labels", "map", "height", "ransac", "none"}))
      ->capture_default_str();
  cmd->add_option("--height-threshold", a->height_threshold, "Ground height (m) for --ground height")
      ->capture_default_str();
  cmd->add_option("--moving-threshold", a->moving_threshold,
                  "Moving/static split without \"moving\" labels: flow this far (m) from the fitted ego motion")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  add_network_domain_options(cmd, a->max_range, a->fov);
  add_gate_threshold_option(cmd, a->gate_threshold);
  add_network_scope_option(cmd, a->network_scope);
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
  cmd->add_option("--first", a->first,
                  "Start at this pair (0-based; of each log: pair k is sweeps k and k + 1, so a drive splits into "
                  "ranges that share no sweep)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--stride", a->stride, "Evaluate every K-th pair only (of a log or a folder of pair files)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  add_log_options(cmd, a->format, a->scene);
  cmd->add_flag("--label-free", a->label_free,
                "Also measure labeled pairs with the label-free measures (pairs without ground truth always are): "
                "the distance from frame 1 moved by the flow to frame 2's nearest non-ground point, by range");
  cmd->add_flag("--cycle", a->cycle,
                "Also run every method backwards (frame 2 to frame 1) and report forward-backward cycle "
                "consistency among the label-free measures (doubles the time)");
  cmd->add_option("--label-free-cap", a->cap, "Cap of each point's label-free distance (m)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--seed", a->seed, "Seed of random sampling (--sampling random)")->capture_default_str();
  cmd->add_flag("--drop-non-finite", a->drop_non_finite, "Drop NaN/Inf points instead of rejecting the file");
  cmd->callback([a, &global] {
    const auto asks = [](const std::vector<std::string>& v) { return std::count(v.begin(), v.end(), "odometry") > 0; };
    a->odometry_wanted = asks(a->ego_motions) || asks(a->baselines);
    run_eval(*a, global);
  });
}

}  // namespace sceneflow::cli
