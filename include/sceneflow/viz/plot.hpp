#pragma once
/// Charts drawn with cairo straight to PNG: lines with confidence bands,
/// markers, bars on explicit bin edges, linear or logarithmic axes, a legend.

#include <optional>
#include <string>
#include <vector>

#include "sceneflow/viz/flow_colour.hpp"

namespace sceneflow::viz {

enum class SeriesStyle { kLine, kLineMarkers, kMarkers, kBars };

struct Series {
  std::string label;
  SeriesStyle style = SeriesStyle::kLine;
  std::vector<double> x;  ///< kBars: ignored, use x_edges
  std::vector<double> y;
  /// Optional band drawn behind the line (e.g. a 95% confidence interval);
  /// same length as y when given.
  std::vector<double> y_low, y_high;
  /// kBars: n + 1 bin edges for n values of y.
  std::vector<double> x_edges;
  std::optional<Rgb> colour;  ///< default: the palette, by series index
};

struct PlotSpec {
  std::string title;
  std::string x_label;
  std::string y_label;
  bool log_x = false;
  bool log_y = false;
  std::optional<double> y_min;  ///< fixes the lower end of the y axis (e.g. 0)
  /// Raises the top of a linear y axis so that the legend (top right) sits above every data point.
  bool legend_headroom = false;
  std::vector<Series> series;
  int width = 960;
  int height = 600;
};

/// The colour of series i when none is given (colour-blind-safe palette).
Rgb palette_colour(std::size_t i);

/// Draws `spec` and writes it as a PNG. Throws core::FileError when the file
/// cannot be written and core::Error for an empty plot, mismatched series
/// lengths or non-positive values on a logarithmic axis. Non-finite values are
/// skipped.
void write_plot_png(const PlotSpec& spec, const std::string& path);

/// "Nice" tick positions (1, 2, 5 x 10^k steps) covering [lo, hi].
std::vector<double> linear_ticks(double lo, double hi, int target_count = 6);

}  // namespace sceneflow::viz
