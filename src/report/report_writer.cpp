#include "report_writer.hpp"

#include <ATen/core/TensorBody.h>
#include <fmt/core.h>
#include <fmt/format.h>
#include <torch/version.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <numeric>
#include <sstream>

#include "sceneflow/core/error.hpp"
#include "sceneflow/core/json_config.hpp"
#include "sceneflow/core/machine.hpp"
#include "sceneflow/core/version.hpp"
#include "sceneflow/io/atomic_file.hpp"
#include "sceneflow/io/npz.hpp"
#include "sceneflow/io/pair_file.hpp"
#include "sceneflow/nn/model_file.hpp"
#include "sceneflow/report/analysis.hpp"
#include "sceneflow/viz/plot.hpp"
#include "sceneflow/viz/render.hpp"
#include "sceneflow/viz/viewer.hpp"

namespace sceneflow::report {

namespace fs = std::filesystem;
using nlohmann::json;

// ---------------------------------------------------------------- point records

void PointRecords::add(const core::FramePair& pair, const infer::FlowPrediction& prediction) {
  if (!pair.flow) return;
  std::vector<std::int64_t> scored;
  for (std::size_t i = 0; i < prediction.predicted.size(); ++i) {
    if (!prediction.ground[i]) scored.push_back(static_cast<std::int64_t>(i));
  }
  const core::Points cloud = core::select_rows(pair.pos1, scored);  // frame t without ground
  const std::vector<float> d = local_density(cloud, 0.1f);
  for (std::size_t k = 0; k < scored.size(); ++k) {
    const auto i = static_cast<Eigen::Index>(scored[k]);
    if (!prediction.predicted[static_cast<std::size_t>(i)]) continue;
    error.push_back((prediction.flow.row(i) - pair.flow->row(i)).norm());
    magnitude.push_back(pair.flow->row(i).norm());
    density.push_back(d[k]);
  }
}

void PointRecords::save(const std::string& path) const {
  const auto n = static_cast<std::int64_t>(error.size());
  io::write_npz(path, {{"error", io::NpyArray::from_vector(error, {n})},
                       {"magnitude", io::NpyArray::from_vector(magnitude, {n})},
                       {"density", io::NpyArray::from_vector(density, {n})}});
}

PointRecords PointRecords::load(const std::string& path) {
  const io::NpzArchive a = io::read_npz(path);
  PointRecords r;
  for (const char* key : {"error", "magnitude", "density"}) {
    if (!a.count(key)) throw core::FileError(path, std::string("missing array '") + key + "'");
  }
  r.error = a.at("error").to_float32();
  r.magnitude = a.at("magnitude").to_float32();
  r.density = a.at("density").to_float32();
  return r;
}

namespace {

// ---------------------------------------------------------------- tables

struct PaperNumbers {
  double epe, acc5, acc10;
};

struct Metric {
  const char* label;
  const char* subset;
  const char* key;
  bool percent;
};
const Metric kMetrics[] = {{"EPE3D (m)", "all", "epe", false},         {"ACC(0.05)", "all", "acc_strict", true},
                           {"ACC(0.1)", "all", "acc_relaxed", true},   {"Outliers", "all", "outliers", true},
                           {"EPE moving (m)", "moving", "epe", false}, {"EPE static (m)", "static", "epe", false},
                           {"EPE 3-way (m)", "three_way", "epe_3way", false}};

double value(const json& eval, const Metric& m) {
  if (std::string(m.subset) == "three_way") {  // eval/three_way.hpp; absent without foreground labels
    const auto it = eval.find("three_way");
    if (it == eval.end() || it->at("full").at(m.key).is_null()) return std::nan("");
    return it->at("full").at(m.key).get<double>();
  }
  const json& node = eval.at(m.subset).at("per_point");
  if (node.value("points", 0) == 0) return std::nan("");
  return node.at(m.key).get<double>();
}

struct Cell {
  double mean = std::nan("");
  double se = 0;  // standard error of the mean over seeds
  int n = 0;
  SeedStatistics statistics() const { return {mean, se, n}; }
};

Cell cell(const ReportInputs& in, const std::vector<std::string>& keys, const Metric& m) {
  std::vector<double> values;
  for (const auto& k : keys) {
    const auto it = in.eval.find(k);
    if (it != in.eval.end()) values.push_back(value(it->second, m));
  }
  const SeedStatistics s = seed_statistics(values);
  return {s.mean, s.standard_error, s.n};
}

std::string format_cell(const Cell& c, bool percent) {
  if (c.n == 0) return "–";
  const double scale = percent ? 100.0 : 1.0;
  const std::string mean = percent ? fmt::format("{:.1f}%", c.mean * scale) : fmt::format("{:.4f}", c.mean);
  if (c.n < 2) return mean;
  return percent ? fmt::format("{} ± {:.1f}", mean, c.se * scale) : fmt::format("{} ± {:.4f}", mean, c.se);
}

struct Row {
  std::string label;
  std::vector<std::string> keys;  // one per seed
  std::optional<PaperNumbers> paper;
};

std::string markdown_table(const ReportInputs& in, const std::vector<Row>& rows, json& out) {
  std::ostringstream md;
  md << "| Training";
  for (const Metric& m : kMetrics) md << " | " << m.label;
  md << " | paper: EPE / ACC(0.05) / ACC(0.1) |\n|";
  for (std::size_t i = 0; i < std::size(kMetrics) + 2; ++i) md << " --- |";
  md << "\n";
  for (const Row& r : rows) {
    md << "| " << r.label;
    json jr = {{"label", r.label}, {"models", r.keys}};
    for (const Metric& m : kMetrics) {
      const Cell c = cell(in, r.keys, m);
      md << " | " << format_cell(c, m.percent);
      jr[std::string(m.subset) + "_" + m.key] = {{"mean", c.n ? json(c.mean) : json()}, {"standard_error", c.se}, {"seeds", c.n}};
    }
    if (r.paper) {
      md << fmt::format(" | {:.3f} / {:.2f}% / {:.2f}%", r.paper->epe, r.paper->acc5, r.paper->acc10);
      jr["paper"] = {{"epe", r.paper->epe}, {"acc_strict", r.paper->acc5 / 100}, {"acc_relaxed", r.paper->acc10 / 100}};
    } else {
      md << " | –";
    }
    md << " |\n";
    out.push_back(jr);
  }
  return md.str();
}

std::vector<std::string> seeded(const std::string& key, const std::vector<std::uint64_t>& seeds) {
  std::vector<std::string> keys;
  for (auto s : seeds) keys.push_back(fmt::format("{}-s{}", key, s));
  return keys;
}

// A sentence comparing two rows by EPE (analysis.hpp: clear only beyond twice the larger standard error).
// `single_seed_se`: the noise scale used when neither side has two seeds, e.g. the largest standard error of
// Table 1.
std::string compare(const ReportInputs& in, const std::vector<std::string>& ours, const std::vector<std::string>& base,
                    const std::string& ours_name, const std::string& base_name, double single_seed_se = 0.0) {
  const Metric& epe = kMetrics[0];
  const Cell a = cell(in, ours, epe), b = cell(in, base, epe);
  if (a.n == 0 || b.n == 0) return "";
  const Comparison c = compare_seed_means(a.statistics(), b.statistics(), single_seed_se);
  const std::string noise =
      c.used_fallback
          ? fmt::format("twice the standard error ({:.4f} m: one seed each here, so the largest standard error of "
                        "Table 1 stands in)",
                        c.margin)
          : fmt::format("twice the larger standard error over seeds ({:.4f} m)", c.margin);
  switch (c.difference) {
    case Difference::kLower:
      return fmt::format("{} has lower EPE than {} ({:.4f} vs {:.4f} m), by more than {}: the paper's effect holds "
                         "here.",
                         ours_name, base_name, a.mean, b.mean, noise);
    case Difference::kHigher:
      return fmt::format("{} has higher EPE than {} ({:.4f} vs {:.4f} m), by more than {}: the paper's effect does "
                         "not show here.",
                         ours_name, base_name, a.mean, b.mean, noise);
    case Difference::kNoClearDifference:
      break;
  }
  return fmt::format("{} and {} ({:.4f} vs {:.4f} m) differ by less than {}: no clear difference.", ours_name,
                     base_name, a.mean, b.mean, noise);
}

// What the ± of the tables means, and how much to trust it with this many seeds.
std::string seeds_sentence(std::size_t seeds) {
  if (seeds < 2) return "One training seed per row: the tables carry no seed spread.";
  return fmt::format(
      "Rows trained with {} seeds read mean ± standard error of the mean over the seeds; a difference counts as "
      "clear only when it exceeds twice the larger standard error of the two rows.{}",
      seeds,
      seeds < 3 ? " With two seeds the standard error is itself very uncertain: treat the spreads as indicative."
                : "");
}

// The largest standard error over seeds of Table 1's trained rows (0 without two seeds).
double table1_noise(const ReportInputs& in, const std::vector<std::uint64_t>& seeds) {
  double noise = 0.0;
  for (const char* row : {"kitti-sup", "kitti-self", "nus-self+kitti-self", "nus-self+kitti-sup"}) {
    std::vector<std::string> keys;
    for (auto s : seeds) keys.push_back(fmt::format("{}-s{}", row, s));
    const Cell c = cell(in, keys, kMetrics[0]);
    if (c.n > 1) noise = std::max(noise, c.se);
  }
  return noise;
}

// How a learned row stands against the trivial baselines (a gain over the pre-trained model can come from
// undoing its wrong motion rather than from learning the flow).
std::string against_baselines(const ReportInputs& in, const std::vector<std::pair<std::string, std::vector<std::string>>>& rows) {
  const Metric& epe = kMetrics[0];
  const Cell zero = cell(in, {"zero flow"}, epe), icp = cell(in, {"ICP (rigid)"}, epe);
  if (zero.n == 0 || icp.n == 0) return "";
  std::string best_name;
  Cell best;
  for (const auto& [name, keys] : rows) {
    const Cell c = cell(in, keys, epe);
    if (c.n > 0 && (best_name.empty() || c.mean < best.mean)) {
      best = c;
      best_name = name;
    }
  }
  if (best_name.empty()) return "";
  const auto relation = [&](const Cell& base) {
    switch (compare_seed_means(best.statistics(), base.statistics()).difference) {
      case Difference::kLower: return "below";
      case Difference::kHigher: return "above";
      case Difference::kNoClearDifference: break;
    }
    return "level with";
  };
  return fmt::format("Against the trivial baselines, the best learned row ({}, {:.4f} m) lies {} zero flow ({:.4f} m) "
                     "and {} the single rigid motion fitted by ICP ({:.4f} m).",
                     best_name, best.mean, relation(zero), zero.mean, relation(icp), icp.mean);
}

// ---------------------------------------------------------------- figures

void epe_binned_figure(const ReportInputs& in, const std::vector<std::pair<std::string, std::string>>& models,
                       bool by_density, const std::string& path) {
  viz::PlotSpec spec;
  spec.title = by_density ? "EPE against local point density" : "EPE against ground-truth flow magnitude";
  spec.x_label = by_density ? "points per m³ within 0.1 m" : "ground-truth flow magnitude (m)";
  spec.y_label = "mean EPE (m), 95% CI";
  spec.y_min = 0.0;
  spec.log_x = by_density;
  std::vector<float> all;
  for (const auto& [key, label] : models) {
    const auto it = in.points.find(key);
    if (it == in.points.end()) continue;
    const auto& v = by_density ? it->second.density : it->second.magnitude;
    all.insert(all.end(), v.begin(), v.end());
  }
  if (all.empty()) return;
  std::vector<double> edges;
  if (by_density) {
    std::vector<float> positive;
    for (float v : all) {
      if (v > 0) positive.push_back(v);
    }
    if (positive.empty()) return;
    const double lo = std::max(1.0, quantile(positive, 0.01)), hi = quantile(positive, 0.99);
    if (!(hi > lo)) return;
    edges = log_edges(lo, hi, 10);
  } else {
    const double hi = quantile(all, 0.99);
    if (!(hi > 0)) return;
    edges = linear_edges(0, hi, 12);
  }
  for (const auto& [key, label] : models) {
    const auto it = in.points.find(key);
    if (it == in.points.end()) continue;
    const BinnedMean b = binned_mean(by_density ? it->second.density : it->second.magnitude, it->second.error, edges,
                                     by_density);
    viz::Series s;
    s.label = label;
    s.style = viz::SeriesStyle::kLineMarkers;
    s.x = b.centres;
    s.y = b.mean;
    s.y_low = b.low;
    s.y_high = b.high;
    spec.series.push_back(std::move(s));
  }
  viz::write_plot_png(spec, path);
}

void error_distribution_figure(const ReportInputs& in, const std::vector<std::pair<std::string, std::string>>& models,
                               const std::string& path) {
  viz::PlotSpec spec;
  spec.title = "Distribution of end-point errors (kitti-like test, every scored point)";
  spec.x_label = "end-point error (m), log-spaced bins";
  spec.y_label = "share of points";
  spec.log_x = true;
  spec.y_min = 0.0;
  const auto edges = log_edges(1e-3, 10.0, 32);
  std::vector<double> centres;
  for (std::size_t k = 0; k + 1 < edges.size(); ++k) centres.push_back(std::sqrt(edges[k] * edges[k + 1]));
  for (const auto& [key, label] : models) {
    const auto it = in.points.find(key);
    if (it == in.points.end()) continue;
    viz::Series s;
    s.label = fmt::format("{} (mean {:.3f} m)", label,
                          it->second.error.empty() ? 0.0
                                                   : std::accumulate(it->second.error.begin(), it->second.error.end(), 0.0) /
                                                         static_cast<double>(it->second.error.size()));
    s.style = viz::SeriesStyle::kLineMarkers;
    s.x = centres;
    s.y = histogram_shares(it->second.error, edges);
    spec.series.push_back(std::move(s));
  }
  if (!spec.series.empty()) viz::write_plot_png(spec, path);
}

// Loss terms and validation values of a run's log.jsonl against step.
void training_curve_figure(const std::string& run_dir, const std::string& title, const std::string& path) {
  std::ifstream in(fs::path(run_dir) / "log.jsonl");
  if (!in) return;
  std::map<std::string, viz::Series> series;
  std::string line;
  static const std::vector<std::string> kSkip = {"type", "step", "steps", "lr", "averaged_steps", "s_per_step",
                                                 "samples_per_s", "data_wait_s", "data_prepare_s", "flipped",
                                                 "eta_s", "eta", "grad_norm"};
  while (std::getline(in, line)) {
    const json r = json::parse(line, nullptr, false);
    if (r.is_discarded() || !r.contains("type") || r["type"] != "train") continue;
    for (const auto& [name, v] : r.items()) {
      if (!v.is_number() || std::find(kSkip.begin(), kSkip.end(), name) != kSkip.end()) continue;
      auto& s = series[name];
      s.label = name;
      s.x.push_back(r["step"].get<double>());
      s.y.push_back(v.get<double>());
    }
  }
  if (series.empty()) return;
  viz::PlotSpec spec;
  spec.title = title;
  spec.x_label = "training step";
  spec.y_label = "loss (m², mean over points)";
  spec.log_y = true;
  for (auto& [name, s] : series) {
    bool positive = std::all_of(s.y.begin(), s.y.end(), [](double v) { return v > 0; });
    if (positive) spec.series.push_back(std::move(s));
  }
  if (!spec.series.empty()) viz::write_plot_png(spec, path);
}

std::string relative(const std::string& path, const std::string& base) {
  return fs::relative(path, base).string();
}

}  // namespace

json write_report(const ReportInputs& in) {
  const Profile& p = in.profile;
  const std::string out = in.out_dir;
  json report = {{"profile", p.name}, {"tables", json::object()}};
  std::ostringstream md;
  md << "# sceneflow reproduction: " << p.name << " profile\n\n";
  md << p.description << ".\n\n";
  md << fmt::format(
      "All numbers are measured on the simulated **kitti-like test split** ({} scenes, ground removed by its labels, "
      "every remaining point of frame t scored, occluded ones included) with {}. EPE3D, ACC and Outliers are "
      "per point over the whole split. "
      "The paper's numbers were measured by the authors on **real KITTI** and are shown for reference only; "
      "their absolute values are not comparable with simulated data.\n\n",
      in.test_files.size(),
      (p.protocol == "chunks"
           ? fmt::format("the authors' protocol: consecutive {}-point windows of both frames centred on the mean of "
                         "frame t, tail dropped",
                         in.num_points)
       : p.protocol == "patches"
           ? fmt::format("local patches: the {} points of each frame nearest to farthest-point seeds of frame t, "
                         "each point taking the flow of its nearest seed's patch",
                         in.num_points)
           : fmt::format("full-resolution inference: {} points of each frame sampled from the whole cloud, the flow "
                         "interpolated (three nearest neighbours) to every point",
                         in.num_points)) +
          (p.ego_motion == "none" ? std::string()
                                  : fmt::format("; frame t+1 compensated by the ego motion ({}) and the network "
                                                "predicting the residual flow",
                                                p.ego_motion)));
  md << seeds_sentence(p.seeds.size()) << "\n\n";
  md << fmt::format("Scaled down from the paper: {} points per frame (paper 2048), batch {} (paper 8), training steps "
                    "per stage: nuscenes-like {}, kitti-like {}; fine-tuning optimiser {}; nuscenes-like sweeps "
                    "cropped to the forward {}° when trained on; datasets: {}.\n\n",
                    p.num_points, p.batch_size, p.steps.value("nuscenes", 0), p.steps.value("kitti", 0),
                    p.optim.empty() ? std::string("Adam lr 1e-4 (the paper's)") : p.optim.dump(),
                    p.nuscenes_crop_fov_deg, p.data.dump());
  if (!in.pretrained.empty() && fs::exists(in.pretrained)) {
    const nn::FlowNet3DOptions m = nn::read_model_options(in.pretrained);
    const auto widths = [](const std::vector<std::int64_t>& v) { return fmt::format("[{}]", fmt::join(v, ",")); };
    md << fmt::format("Network (the pre-trained model's): sampled points {}/{}/{}/{}, widths sa1 {}, sa2 {}, flow "
                      "embedding {}, sa3 {}, sa4 {} (paper: 1024/256/64/16 of 2048 points, widths [32,32,64], "
                      "[64,64,128], [128,128,128], [128,128,256], [256,256,512]).\n\n",
                      m.sa1().npoint(), m.sa2().npoint(), m.sa3().npoint(), m.sa4().npoint(), widths(m.sa1().mlp()),
                      widths(m.sa2().mlp()), widths(m.flow_embedding().mlp()), widths(m.sa3().mlp()),
                      widths(m.sa4().mlp()));
  }

  const bool table1 = std::find(p.tables.begin(), p.tables.end(), "table1") != p.tables.end();
  if (table1) {
    std::vector<Row> rows = {
        {"No fine-tuning (pre-trained on flying)", {"no-finetune"}, PaperNumbers{0.122, 25.37, 57.85}},
        {"KITTI-like (supervised)", seeded("kitti-sup", p.seeds), PaperNumbers{0.100, 31.42, 66.12}},
        {"KITTI-like (self-supervised)", seeded("kitti-self", p.seeds), PaperNumbers{0.126, 32.00, 73.64}},
        {"nuScenes-like (self) + KITTI-like (self)", seeded("nus-self+kitti-self", p.seeds), PaperNumbers{0.105, 46.48, 79.42}},
        {"nuScenes-like (self) + KITTI-like (supervised)", seeded("nus-self+kitti-sup", p.seeds), PaperNumbers{0.091, 47.92, 79.63}},
        {"Baseline: zero flow", {"zero flow"}, std::nullopt},
        {"Baseline: ICP rigid motion", {"ICP (rigid)"}, std::nullopt},
    };
    json table = json::array();
    md << "## Table 1: levels of supervision\n\n" << markdown_table(in, rows, table) << "\n";
    md << compare(in, seeded("nus-self+kitti-self", p.seeds), {"no-finetune"}, "Self-supervised training without labels",
                  "the pre-trained model")
       << " ";
    md << compare(in, seeded("nus-self+kitti-sup", p.seeds), seeded("kitti-sup", p.seeds),
                  "Self-supervised nuScenes-like training followed by supervised KITTI-like training",
                  "supervised KITTI-like training alone")
       << " ";
    md << compare(in, seeded("nus-self+kitti-self", p.seeds), {"zero flow"}, "Self-supervised training without labels",
                  "zero flow")
       << " ";
    md << against_baselines(in, {{"KITTI-like supervised", seeded("kitti-sup", p.seeds)},
                                 {"KITTI-like self-supervised", seeded("kitti-self", p.seeds)},
                                 {"nuScenes-like + KITTI-like self-supervised", seeded("nus-self+kitti-self", p.seeds)},
                                 {"nuScenes-like self + KITTI-like supervised", seeded("nus-self+kitti-sup", p.seeds)}})
       << "\n\n";
    report["tables"]["table1"] = table;
  }
  const double noise = table1_noise(in, p.seeds);
  const auto ablation_rows = [&](std::initializer_list<std::tuple<const char*, const char*, PaperNumbers>> spec) {
    std::vector<Row> rows;
    for (const auto& [label, variant, paper] : spec) {
      if (std::string(variant) == "no-finetune") {
        rows.push_back({label, {"no-finetune"}, paper});
      } else {
        rows.push_back({label, seeded(std::string("ablation-") + variant, p.ablation_seeds), paper});
      }
    }
    return rows;
  };
  for (const auto& t : p.tables) {
    json table = json::array();
    if (t == "ablation") {
      md << "## Table 2: cumulative ablation (self-supervised, nuScenes-like + KITTI-like)\n\n"
         << markdown_table(in,
                           ablation_rows({{"NN + cycle + anchoring + flip (full)", "full", {0.105, 46.48, 79.42}},
                                          {"NN + cycle + anchoring", "no-flip", {0.107, 40.03, 72.20}},
                                          {"NN + cycle (no anchoring, no flip)", "no-flip-no-anchor", {0.146, 30.21, 48.57}},
                                          {"NN only", "nn-only", {0.108, 42.00, 78.51}},
                                          {"no fine-tuning", "no-finetune", {0.122, 25.37, 57.85}}}),
                           table)
         << "\n"
         << compare(in, seeded("ablation-full", p.ablation_seeds), seeded("ablation-no-flip-no-anchor", p.ablation_seeds),
                    "The full method", "the un-anchored cycle without flip", noise)
         << "\n\n";
    } else if (t == "leave_one_out") {
      md << "## Supplementary: leave-one-out ablation (self-supervised, nuScenes-like + KITTI-like)\n\n"
         << markdown_table(in,
                           ablation_rows({{"without NN loss", "no-nn", {0.1768, 15.90, 35.81}},
                                          {"without cycle loss (and anchoring)", "no-cycle", {0.1102, 30.80, 73.27}},
                                          {"without anchoring", "no-anchor", {0.1493, 22.97, 49.58}},
                                          {"without flip", "no-flip", {0.1072, 40.03, 72.20}},
                                          {"full method", "full", {0.1053, 46.48, 79.42}}}),
                           table)
         << "\n"
         << compare(in, seeded("ablation-full", p.ablation_seeds), seeded("ablation-no-anchor", p.ablation_seeds),
                    "The full method", "the method without anchoring", noise)
         << "\n\n";
    } else if (t == "lambda") {
      md << "## Table 3: the anchoring weight λ (self-supervised, nuScenes-like + KITTI-like)\n\n"
         << markdown_table(in,
                           ablation_rows({{"λ = 0", "lambda-0", {0.120, 24.09, 73.20}},
                                          {"λ = 0.25", "lambda-0.25", {0.122, 26.41, 65.57}},
                                          {"λ = 0.5", "full", {0.105, 46.48, 79.42}},
                                          {"λ = 0.75", "lambda-0.75", {0.125, 23.59, 62.96}},
                                          {"λ = 1 (plain cycle)", "no-anchor", {0.149, 22.97, 49.58}}}),
                           table)
         << "\n"
         << compare(in, seeded("ablation-full", p.ablation_seeds), seeded("ablation-no-anchor", p.ablation_seeds),
                    "λ = 0.5", "λ = 1", noise)
         << "\n\n";
    } else {
      continue;
    }
    report["tables"][t] = table;
  }

  // Figures.
  md << "## Figures\n\n";
  std::vector<std::string> figures;
  if (table1) {
    const std::string s = fmt::format("-s{}", p.seeds.front());
    const std::vector<std::pair<std::string, std::string>> fig4 = {
        {"no-finetune", "no fine-tuning"},
        {"nus-self+kitti-self" + s, "ours: nuScenes-like + KITTI-like self-supervised"},
        {"nus-self+kitti-sup" + s, "ours: + KITTI-like supervised"}};
    const std::string magnitude = (fs::path(out) / "epe_vs_flow_magnitude.png").string();
    epe_binned_figure(in, fig4, false, magnitude);
    const std::string density = (fs::path(out) / "epe_vs_density.png").string();
    epe_binned_figure(in, fig4, true, density);
    const std::string distribution = (fs::path(out) / "error_distribution.png").string();
    error_distribution_figure(in, {{"kitti-sup" + s, "KITTI-like supervised"}, {"nus-self+kitti-sup" + s, "ours: nuScenes-like self + KITTI-like sup."}},
                              distribution);
    for (const auto& f : {magnitude, density, distribution}) {
      if (fs::exists(f)) figures.push_back(f);
    }
  }
  for (const auto& run : in.runs_for_curves) {
    if (run.find(fmt::format("-s{}", p.seeds.front())) == std::string::npos) continue;
    const std::string f = (fs::path(out) / ("training_" + run + ".png")).string();
    training_curve_figure((fs::path(out) / "runs" / run).string(), "Training curve: " + run, f);
    if (fs::exists(f)) figures.push_back(f);
  }

  // Qualitative renders: ours (self-supervised, no labels) beside the pre-trained baseline.
  std::vector<std::string> renders;
  std::vector<viz::ViewerFrame> viewer_frames;
  const std::string ours_model =
      (fs::path(out) / "runs" / fmt::format("nus-self+kitti-self-full-s{}", p.seeds.front()) / "model-last.pt").string();
  if (table1 && fs::exists(ours_model)) {
    nn::FlowNet3D ours = nn::load_model(ours_model);
    nn::FlowNet3D baseline = nn::load_model(in.pretrained);
    infer::InferenceOptions inference;
    inference.protocol = p.protocol == "chunks" ? infer::Protocol::kChunksAll : infer::parse_protocol(p.protocol);
    inference.sampling = infer::Sampling::kRandom;
    inference.ego.source = registration::parse_ego_motion(p.ego_motion, "profile.ego_motion");
    inference.num_points = p.num_points;
    inference.ground.method = data::GroundRemoval::kLabels;
    inference.device = in.options.device;
    const auto count = std::min<std::size_t>(in.test_files.size(), static_cast<std::size_t>(std::max<std::int64_t>(0, p.render_scenes)));
    for (std::size_t k = 0; k < count; ++k) {
      const core::FramePair pair = io::read_pair(in.test_files[k]);
      const auto a = infer::predict_flow(ours, pair, inference);
      const auto b = infer::predict_flow(baseline, pair, inference);
      std::vector<std::int64_t> keep;
      for (std::size_t i = 0; i < a.ground.size(); ++i) {
        if (!a.ground[i]) keep.push_back(static_cast<std::int64_t>(i));
      }
      std::vector<std::int64_t> keep2;
      const auto& g2 = pair.labels2.at("ground");
      for (std::size_t i = 0; i < g2.size(); ++i) {
        if (!g2[i]) keep2.push_back(static_cast<std::int64_t>(i));
      }
      const core::Points pos1 = core::select_rows(pair.pos1, keep), pos2 = core::select_rows(pair.pos2, keep2);
      std::vector<viz::Panel> panels;
      for (const auto kind : {viz::ViewKind::kBirdsEye, viz::ViewKind::kPerspective}) {
        const std::string view = kind == viz::ViewKind::kBirdsEye ? "bird's-eye" : "perspective";
        viz::Panel pa, pb;
        pa.view.kind = pb.view.kind = kind;
        pa.view.title = "ours, self-supervised (" + view + ")";
        pb.view.title = "baseline, no fine-tuning (" + view + ")";
        pa.layers = viz::pair_layers(pos1, pos2, core::select_rows(a.flow, keep), "t + ours");
        pb.layers = viz::pair_layers(pos1, pos2, core::select_rows(b.flow, keep), "t + baseline", viz::Rgb{190, 0, 190});
        panels.push_back(std::move(pa));
        panels.push_back(std::move(pb));
      }
      viz::Panel coloured;
      coloured.view.title = "ground truth, coloured by flow (hue = direction, saturation = magnitude)";
      viz::CloudLayer layer;
      layer.points = pos1;
      layer.colours = viz::flow_colours(core::select_rows(*pair.flow, keep));
      layer.point_radius = 1.5;
      coloured.layers.push_back(std::move(layer));
      panels.push_back(std::move(coloured));
      const std::string f = (fs::path(out) / fmt::format("render_scene{}.png", k)).string();
      viz::write_render_png(panels, f, 2);
      renders.push_back(f);
      viz::ViewerFrame frame;
      frame.name = fs::path(in.test_files[k]).stem().string();
      frame.pos1 = pos1;
      frame.pos2 = pos2;
      frame.predictions = {{"ours", core::select_rows(a.flow, keep)}, {"baseline", core::select_rows(b.flow, keep)}};
      frame.ground_truth = core::select_rows(*pair.flow, keep);
      viewer_frames.push_back(std::move(frame));
    }
  }
  // The same scenes in 3D, when the viewer's code (three.js) is at hand.
  std::string viewer;
  if (!viewer_frames.empty() && !in.options.viewer_folders.empty()) {
    try {
      const viz::ViewerAssets assets = viz::find_viewer_assets(in.options.viewer_folders);
      viewer = (fs::path(out) / "viewer.html").string();
      viz::ViewerOptions o;
      o.title = "sceneflow reproduce " + p.name + ": test scenes";
      viz::write_viewer_html(viewer, viewer_frames, o, assets);
    } catch (const core::Error& e) {
      viewer.clear();
      if (in.options.log) in.options.log(std::string("no 3D viewer in the report: ") + e.what());
    }
  }
  for (const auto& f : figures) md << "![" << fs::path(f).stem().string() << "](" << relative(f, out) << ")\n\n";
  if (!renders.empty()) {
    md << "## Qualitative results\n\nFrame t (red), frame t+1 (green), frame t moved by the predicted flow (blue: ours, "
          "self-supervised nuScenes-like + KITTI-like; purple: the pre-trained baseline), ground removed.\n\n";
    for (const auto& f : renders) md << "![" << fs::path(f).stem().string() << "](" << relative(f, out) << ")\n\n";
    if (!viewer.empty()) {
      md << "The same scenes in 3D, with the ground truth and either model's flow, per-point error and arrows: ["
         << relative(viewer, out) << "](" << relative(viewer, out) << ") (one self-contained file; open it in a "
         << "browser).\n\n";
    }
  }

  // Provenance.
  md << "## Provenance\n\n";
  const core::CpuInfo cpu = core::cpu_info();
  std::string features;
  for (const auto& f : cpu.features) features += (features.empty() ? "" : " ") + f;
  md << fmt::format("- CPU: {} ({}); results are bit-identical only on the same kind of CPU with the same thread "
                    "count\n",
                    cpu.model, features.empty() ? "no vector extensions detected" : features);
  md << fmt::format("- sceneflow {}, commit {}\n- LibTorch {}, Eigen {}.{}.{}\n- threads: {}, device: {}\n- profile: {}, "
                    "seeds {}, data seed {}\n- pre-trained model: {}\n- wall time of this invocation: {:.0f} s\n",
                    core::version(), in.options.commit.empty() ? "unknown" : in.options.commit, TORCH_VERSION,
                    EIGEN_WORLD_VERSION, EIGEN_MAJOR_VERSION, EIGEN_MINOR_VERSION, in.options.threads,
                    in.options.device, p.name, json(p.seeds).dump(), p.data_seed, in.pretrained, in.wall_seconds);
  md << "\n| stage | wall time (s) |\n| --- | --- |\n";
  double total = 0;
  for (const auto& [name, s] : in.stages.at("stages").items()) {
    md << fmt::format("| {} | {:.0f} |\n", name, s.at("seconds").get<double>());
    total += s.at("seconds").get<double>();
  }
  md << fmt::format("| **all stages** | **{:.0f}** |\n", total);

  report["stages"] = in.stages;
  report["figures"] = figures;
  report["renders"] = renders;
  if (!viewer.empty()) report["viewer"] = viewer;
  report["eval"] = in.eval;
  report["provenance"] = {{"version", core::version()}, {"commit", in.options.commit}, {"libtorch", TORCH_VERSION},
                          {"threads", in.options.threads}, {"device", in.options.device}, {"seeds", p.seeds},
                          {"cpu", {{"model", cpu.model}, {"features", cpu.features}}},
                          {"data_seed", p.data_seed}, {"pretrained", in.pretrained}, {"stage_seconds", total}};
  const std::string text = md.str();
  io::write_file_atomically((fs::path(out) / "report.md").string(), std::vector<std::uint8_t>(text.begin(), text.end()));
  const std::string js = report.dump(2);
  io::write_file_atomically((fs::path(out) / "report.json").string(), std::vector<std::uint8_t>(js.begin(), js.end()));
  report["markdown"] = text;
  return report;
}

}  // namespace sceneflow::report
