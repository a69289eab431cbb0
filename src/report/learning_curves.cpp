#include "sceneflow/report/learning_curves.hpp"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "sceneflow/core/error.hpp"
#include "sceneflow/viz/plot.hpp"

namespace sceneflow::report {

namespace fs = std::filesystem;
using nlohmann::json;

std::vector<CurvePoint> read_learning_curve(const std::string& run_dir, const std::string& metric) {
  const std::string log = (fs::path(run_dir) / "log.jsonl").string();
  std::ifstream in(log);
  if (!in) throw core::FileError(log, "cannot read the run's log");
  std::vector<CurvePoint> out;
  double seconds = 0;
  std::string line;
  while (std::getline(in, line)) {
    const json r = json::parse(line, nullptr, false);
    if (r.is_discarded() || !r.is_object() || !r.contains("type")) continue;  // a line cut by a kill
    if (r["type"] == "train") {
      seconds += r.value("s_per_step", 0.0) * r.value("averaged_steps", 0.0);
    } else if (r["type"] == "val" && r.contains(metric) && r[metric].is_number()) {
      CurvePoint p;
      p.step = r.value("step", 0.0);
      p.seconds = seconds;
      p.value = r[metric].get<double>();
      const std::string zero = "zero_" + metric;
      if (r.contains(zero) && r[zero].is_number()) p.zero = r[zero].get<double>();
      out.push_back(p);
    }
  }
  if (out.empty()) throw core::FileError(log, "has no validation record with '" + metric + "'");
  return out;
}

void write_learning_curves(const std::vector<std::string>& run_dirs, const std::vector<std::string>& labels,
                           const std::string& metric, const std::string& x_axis, const std::string& path) {
  if (x_axis != "step" && x_axis != "time") {
    throw core::ConfigError("x", "must be step or time, got '" + x_axis + "'");
  }
  viz::PlotSpec spec;
  spec.title = "Validation " + metric;
  spec.x_label = x_axis == "step" ? "training step" : "training time (min, this run's own compute)";
  spec.y_label = metric == "epe" ? "EPE3D (m)" : metric;
  spec.y_min = 0.0;
  spec.legend_headroom = true;
  std::vector<viz::Series> zero_levels;
  for (std::size_t r = 0; r < run_dirs.size(); ++r) {
    const std::vector<CurvePoint> curve = read_learning_curve(run_dirs[r], metric);
    const std::string label =
        r < labels.size() && !labels[r].empty() ? labels[r] : fs::path(run_dirs[r]).filename().string();
    viz::Series line, zero;
    line.label = label;
    line.style = viz::SeriesStyle::kLineMarkers;
    line.colour = viz::palette_colour(r);
    zero.label = label;
    zero.style = viz::SeriesStyle::kLine;
    zero.colour = viz::palette_colour(r);
    for (const CurvePoint& p : curve) {
      const double x = x_axis == "step" ? p.step : p.seconds / 60.0;
      line.x.push_back(x);
      line.y.push_back(p.value);
      if (p.zero >= 0) {
        zero.x.push_back(x);
        zero.y.push_back(p.zero);
      }
    }
    spec.series.push_back(std::move(line));
    if (zero.x.empty()) continue;
    // Runs validated on the same points share one zero level (equal values where both have it): draw it once,
    // as long as the longest of them.
    const auto same = std::find_if(zero_levels.begin(), zero_levels.end(), [&](const viz::Series& z) {
      const std::size_t n = std::min(z.x.size(), zero.x.size());
      return std::equal(z.y.begin(), z.y.begin() + n, zero.y.begin());
    });
    if (same == zero_levels.end()) {
      zero_levels.push_back(std::move(zero));
    } else if (zero.x.size() > same->x.size()) {
      same->x = zero.x;
      same->y = zero.y;
    }
  }
  for (auto& z : zero_levels) {
    if (zero_levels.size() == 1) {
      z.label = "zero prediction";
      z.colour = viz::Rgb{110, 110, 110};  // shared by every run: in none of their colours
    } else {
      z.label = "zero prediction (" + z.label + ")";
    }
    spec.series.push_back(std::move(z));
  }
  viz::write_plot_png(spec, path);
}

}  // namespace sceneflow::report
