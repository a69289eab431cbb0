#include "sceneflow/viz/plot.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/core.h>
#include <limits>

#include "png_surface.hpp"
#include "sceneflow/core/error.hpp"

namespace sceneflow::viz {

Rgb palette_colour(std::size_t i) {
  // Okabe–Ito colours, distinguishable with the common colour-vision deficiencies.
  static const Rgb kPalette[] = {{0, 114, 178},  {213, 94, 0},  {0, 158, 115}, {204, 121, 167},
                                 {230, 159, 0},  {86, 180, 233}, {0, 0, 0},    {240, 228, 66}};
  return kPalette[i % (sizeof(kPalette) / sizeof(kPalette[0]))];
}

std::vector<double> linear_ticks(double lo, double hi, int target_count) {
  if (!(hi > lo)) return {lo};
  const double raw = (hi - lo) / std::max(1, target_count);
  const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  double step = magnitude;
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    step = m * magnitude;
    if (step >= raw) break;
  }
  std::vector<double> ticks;
  for (double t = std::ceil(lo / step - 1e-9) * step; t <= hi + step * 1e-9; t += step) {
    ticks.push_back(std::abs(t) < step * 1e-9 ? 0.0 : t);
  }
  return ticks;
}

namespace {

struct Range {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  void add(double v, bool log) {
    if (!std::isfinite(v) || (log && v <= 0)) return;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  bool empty() const { return !(hi >= lo); }
};

// Data space to pixels on one axis.
struct Axis {
  double lo, hi;
  bool log;
  double p0, p1;  // pixel positions of lo and hi
  double map(double v) const {
    const double t = log ? (std::log10(v) - std::log10(lo)) / (std::log10(hi) - std::log10(lo)) : (v - lo) / (hi - lo);
    return p0 + t * (p1 - p0);
  }
};

void pad(Range& r, bool log, std::optional<double> fixed_lo = std::nullopt) {
  if (log) {
    if (r.hi <= r.lo) r.hi = r.lo * 10;
    r.lo /= 1.3;
    r.hi *= 1.3;
  } else {
    double span = r.hi - r.lo;
    if (span <= 0) span = std::max(1e-9, std::abs(r.hi));
    r.lo -= 0.05 * span;
    r.hi += 0.05 * span;
  }
  if (fixed_lo) r.lo = *fixed_lo;
  if (!(r.hi > r.lo)) r.hi = r.lo + 1;
}

std::string tick_label(double v) {
  const double a = std::abs(v);
  if (a == 0) return "0";
  if (a >= 1e4 || a < 1e-3) return fmt::format("{:.0e}", v);
  if (a >= 100) return fmt::format("{:.0f}", v);
  if (a >= 1) return fmt::format("{:.4g}", v);
  return fmt::format("{:.3g}", v);
}

std::vector<double> log_ticks(double lo, double hi) {
  std::vector<double> ticks;
  for (int e = static_cast<int>(std::floor(std::log10(lo))); e <= static_cast<int>(std::ceil(std::log10(hi))); ++e) {
    const double t = std::pow(10.0, e);
    if (t >= lo * 0.999 && t <= hi * 1.001) ticks.push_back(t);
  }
  if (ticks.size() < 2) {  // a narrow range: add 2 and 5 multiples
    ticks.clear();
    for (int e = static_cast<int>(std::floor(std::log10(lo))); e <= static_cast<int>(std::ceil(std::log10(hi))); ++e) {
      for (double m : {1.0, 2.0, 5.0}) {
        const double t = m * std::pow(10.0, e);
        if (t >= lo && t <= hi) ticks.push_back(t);
      }
    }
  }
  return ticks;
}

void set_colour(cairo_t* cr, const Rgb& c, double alpha = 1.0) {
  cairo_set_source_rgba(cr, c[0] / 255.0, c[1] / 255.0, c[2] / 255.0, alpha);
}

void validate(const PlotSpec& spec) {
  if (spec.series.empty()) throw core::Error("plot '" + spec.title + "': no series");
  for (const auto& s : spec.series) {
    const std::string where = "plot '" + spec.title + "', series '" + s.label + "'";
    if (s.style == SeriesStyle::kBars) {
      if (s.x_edges.size() != s.y.size() + 1) throw core::Error(where + ": bars need one more edge than values");
    } else if (s.x.size() != s.y.size()) {
      throw core::Error(where + ": x and y lengths differ");
    }
    if ((!s.y_low.empty() || !s.y_high.empty()) && (s.y_low.size() != s.y.size() || s.y_high.size() != s.y.size())) {
      throw core::Error(where + ": the band must have one low and one high value per point");
    }
  }
}

}  // namespace

void write_plot_png(const PlotSpec& spec, const std::string& path) {
  validate(spec);
  Range xr, yr;
  for (const auto& s : spec.series) {
    if (s.style == SeriesStyle::kBars) {
      for (double e : s.x_edges) xr.add(e, spec.log_x);
      if (!spec.log_y) yr.add(0.0, false);
    } else {
      for (double v : s.x) xr.add(v, spec.log_x);
    }
    for (double v : s.y) yr.add(v, spec.log_y);
    for (double v : s.y_low) yr.add(v, spec.log_y);
    for (double v : s.y_high) yr.add(v, spec.log_y);
  }
  if (xr.empty() || yr.empty()) throw core::Error("plot '" + spec.title + "': no finite data to draw");
  if (spec.y_min) yr.add(*spec.y_min, spec.log_y);
  pad(xr, spec.log_x);
  pad(yr, spec.log_y, spec.y_min);
  const double left = 90, right = 30, top = spec.title.empty() ? 30 : 60, bottom = 75;
  if (spec.legend_headroom && !spec.log_y) {
    std::size_t rows = 0;
    for (const auto& s : spec.series) rows += s.label.empty() ? 0 : 1;
    // The legend box is 22 px a row + 10, drawn 10 px below the top of the plot area.
    const double plot_height = spec.height - top - bottom;
    const double share = std::min(0.8, (22.0 * static_cast<double>(rows) + 30.0) / plot_height);
    if (rows > 0) yr.hi = yr.lo + (yr.hi - yr.lo) / (1.0 - share);
  }

  auto [surface, context] = detail::make_canvas(spec.width, spec.height);
  cairo_t* cr = context.get();
  const Axis ax{xr.lo, xr.hi, spec.log_x, left, spec.width - right};
  const Axis ay{yr.lo, yr.hi, spec.log_y, spec.height - bottom, top};

  // Grid, ticks and labels.
  cairo_set_line_width(cr, 1.0);
  const auto xt = spec.log_x ? log_ticks(xr.lo, xr.hi) : linear_ticks(xr.lo, xr.hi);
  const auto yt = spec.log_y ? log_ticks(yr.lo, yr.hi) : linear_ticks(yr.lo, yr.hi);
  for (double t : xt) {
    const double px = ax.map(t);
    cairo_set_source_rgb(cr, 0.9, 0.9, 0.9);
    cairo_move_to(cr, px, ay.p1);
    cairo_line_to(cr, px, ay.p0);
    cairo_stroke(cr);
    cairo_set_source_rgb(cr, 0.15, 0.15, 0.15);
    detail::draw_text(cr, tick_label(t), px, ay.p0 + 22, 14, 0.5);
  }
  for (double t : yt) {
    const double py = ay.map(t);
    cairo_set_source_rgb(cr, 0.9, 0.9, 0.9);
    cairo_move_to(cr, ax.p0, py);
    cairo_line_to(cr, ax.p1, py);
    cairo_stroke(cr);
    cairo_set_source_rgb(cr, 0.15, 0.15, 0.15);
    detail::draw_text(cr, tick_label(t), ax.p0 - 8, py, 14, 1.0, 0.5);
  }
  cairo_set_source_rgb(cr, 0.2, 0.2, 0.2);
  cairo_rectangle(cr, ax.p0, ay.p1, ax.p1 - ax.p0, ay.p0 - ay.p1);
  cairo_stroke(cr);

  cairo_save(cr);
  cairo_rectangle(cr, ax.p0, ay.p1, ax.p1 - ax.p0, ay.p0 - ay.p1);
  cairo_clip(cr);
  for (std::size_t si = 0; si < spec.series.size(); ++si) {
    const Series& s = spec.series[si];
    const Rgb colour = s.colour.value_or(palette_colour(si));
    const auto ok = [&](double x, double y) {
      return std::isfinite(x) && std::isfinite(y) && (!spec.log_x || x > 0) && (!spec.log_y || y > 0);
    };
    if (s.style == SeriesStyle::kBars) {
      set_colour(cr, colour, 0.75);
      for (std::size_t i = 0; i < s.y.size(); ++i) {
        if (!ok(s.x_edges[i], s.y[i]) || !ok(s.x_edges[i + 1], s.y[i])) continue;
        const double base = spec.log_y ? ay.p0 : ay.map(std::max(0.0, yr.lo));
        const double x0 = ax.map(s.x_edges[i]), x1 = ax.map(s.x_edges[i + 1]);
        cairo_rectangle(cr, x0 + 0.5, ay.map(s.y[i]), std::max(1.0, x1 - x0 - 1.0), base - ay.map(s.y[i]));
      }
      cairo_fill(cr);
      continue;
    }
    if (!s.y_low.empty()) {  // band: upper edge forward, lower edge back
      set_colour(cr, colour, 0.2);
      bool started = false;
      for (std::size_t i = 0; i < s.x.size(); ++i) {
        if (!ok(s.x[i], s.y_high[i])) continue;
        (started ? cairo_line_to : cairo_move_to)(cr, ax.map(s.x[i]), ay.map(s.y_high[i]));
        started = true;
      }
      for (std::size_t i = s.x.size(); i-- > 0;) {
        if (!ok(s.x[i], s.y_low[i])) continue;
        cairo_line_to(cr, ax.map(s.x[i]), ay.map(s.y_low[i]));
      }
      cairo_close_path(cr);
      cairo_fill(cr);
    }
    set_colour(cr, colour);
    if (s.style != SeriesStyle::kMarkers) {
      cairo_set_line_width(cr, 2.5);
      bool started = false;
      for (std::size_t i = 0; i < s.x.size(); ++i) {
        if (!ok(s.x[i], s.y[i])) {
          started = false;
          continue;
        }
        (started ? cairo_line_to : cairo_move_to)(cr, ax.map(s.x[i]), ay.map(s.y[i]));
        started = true;
      }
      cairo_stroke(cr);
    }
    if (s.style != SeriesStyle::kLine) {
      for (std::size_t i = 0; i < s.x.size(); ++i) {
        if (!ok(s.x[i], s.y[i])) continue;
        cairo_arc(cr, ax.map(s.x[i]), ay.map(s.y[i]), 4.0, 0, 2 * M_PI);
        cairo_fill(cr);
      }
    }
  }
  cairo_restore(cr);

  // Titles.
  cairo_set_source_rgb(cr, 0, 0, 0);
  if (!spec.title.empty()) detail::draw_text(cr, spec.title, spec.width / 2.0, 32, 19, 0.5, 0.5, true);
  detail::draw_text(cr, spec.x_label, (ax.p0 + ax.p1) / 2, spec.height - 22, 16, 0.5);
  cairo_save(cr);
  cairo_translate(cr, 24, (ay.p0 + ay.p1) / 2);
  cairo_rotate(cr, -M_PI / 2);
  detail::draw_text(cr, spec.y_label, 0, 0, 16, 0.5, 0.5);
  cairo_restore(cr);

  // Legend, top right inside the plot, for labeled series.
  std::vector<std::size_t> labeled;
  double widest = 0;
  for (std::size_t si = 0; si < spec.series.size(); ++si) {
    if (spec.series[si].label.empty()) continue;
    labeled.push_back(si);
    widest = std::max(widest, detail::text_width(cr, spec.series[si].label, 14));
  }
  if (!labeled.empty()) {
    const double row = 22, w = widest + 50, h = row * labeled.size() + 10;
    const double x0 = ax.p1 - w - 10, y0 = ay.p1 + 10;
    cairo_set_source_rgba(cr, 1, 1, 1, 0.85);
    cairo_rectangle(cr, x0, y0, w, h);
    cairo_fill_preserve(cr);
    cairo_set_source_rgb(cr, 0.6, 0.6, 0.6);
    cairo_set_line_width(cr, 1);
    cairo_stroke(cr);
    for (std::size_t k = 0; k < labeled.size(); ++k) {
      const Series& s = spec.series[labeled[k]];
      const double cy = y0 + 5 + row * (k + 0.5);
      set_colour(cr, s.colour.value_or(palette_colour(labeled[k])));
      if (s.style == SeriesStyle::kBars) {
        cairo_rectangle(cr, x0 + 10, cy - 6, 24, 12);
        cairo_fill(cr);
      } else {
        cairo_set_line_width(cr, 3);
        cairo_move_to(cr, x0 + 10, cy);
        cairo_line_to(cr, x0 + 34, cy);
        cairo_stroke(cr);
      }
      cairo_set_source_rgb(cr, 0, 0, 0);
      detail::draw_text(cr, s.label, x0 + 42, cy, 14, 0.0, 0.5);
    }
  }
  detail::write_png(surface.get(), path);
}

}  // namespace sceneflow::viz
