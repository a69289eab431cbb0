#include "sceneflow/viz/plot.hpp"

#include <cairo.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "sceneflow/core/error.hpp"

namespace sceneflow::viz {
namespace {

std::string temp_png(const std::string& name) { return ::testing::TempDir() + "/sceneflow_plot_" + name + ".png"; }

// Reads a PNG back and returns its size and the colour at (x, y).
struct Pixel {
  int width = 0, height = 0;
  Rgb rgb{};
};
Pixel read_pixel(const std::string& path, int x, int y) {
  cairo_surface_t* s = cairo_image_surface_create_from_png(path.c_str());
  Pixel p;
  if (cairo_surface_status(s) == CAIRO_STATUS_SUCCESS) {
    p.width = cairo_image_surface_get_width(s);
    p.height = cairo_image_surface_get_height(s);
    const unsigned char* data = cairo_image_surface_get_data(s);
    const auto* px = reinterpret_cast<const std::uint32_t*>(data + y * cairo_image_surface_get_stride(s)) + x;
    p.rgb = {static_cast<std::uint8_t>((*px >> 16) & 255), static_cast<std::uint8_t>((*px >> 8) & 255),
             static_cast<std::uint8_t>(*px & 255)};
  }
  cairo_surface_destroy(s);
  return p;
}

TEST(LinearTicks, AreNiceStepsCoveringTheRange) {
  EXPECT_EQ(linear_ticks(0, 1, 5), (std::vector<double>{0, 0.2, 0.4, 0.6000000000000001, 0.8, 1}));
  const auto t = linear_ticks(-3, 17, 4);
  ASSERT_GE(t.size(), 3u);
  EXPECT_DOUBLE_EQ(t[1] - t[0], 5);
  EXPECT_GE(t.front(), -3);
  EXPECT_LE(t.back(), 17);
}

// A 400 x 300 plot of one red bar from 0 to 1 across the whole x range.
PlotSpec red_bar_plot(const std::string& title) {
  PlotSpec spec;
  spec.title = title;
  spec.width = 400;
  spec.height = 300;
  Series bars;
  bars.label = "share";
  bars.style = SeriesStyle::kBars;
  bars.x_edges = {0, 1};
  bars.y = {1};
  bars.colour = Rgb{255, 0, 0};
  spec.series.push_back(bars);
  return spec;
}

TEST(WritePlotPng, WritesImageOfRequestedSizeWithTheSeriesColour) {
  PlotSpec spec = red_bar_plot("EPE against flow magnitude");
  spec.x_label = "flow magnitude (m)";
  spec.y_label = "EPE (m)";
  const std::string path = temp_png("bars");
  write_plot_png(spec, path);
  // One bar filling the whole x range from 0 to the top: the plot's centre is (blended) red.
  const Pixel p = read_pixel(path, 200, 200);
  EXPECT_EQ(p.width, 400);
  EXPECT_EQ(p.height, 300);
  EXPECT_GT(p.rgb[0], 200);
  EXPECT_LT(p.rgb[1], 100);
}

TEST(WritePlotPng, LegendHeadroomLiftsTheAxisAboveTheData) {
  // A red bar from 0 to 1 across the whole range: without headroom its top nearly reaches the top of the plot
  // area (y 60 to 225 here); with it the axis rises until the legend's row fits above the bar.
  PlotSpec spec = red_bar_plot("t");
  const std::string plain = temp_png("no_headroom"), lifted = temp_png("headroom");
  write_plot_png(spec, plain);
  spec.legend_headroom = true;
  write_plot_png(spec, lifted);
  const int x = 150, y = 60 + 165 / 5;  // left of the legend, a fifth of the way down the plot area
  EXPECT_GT(read_pixel(plain, x, y).rgb[0], 200);
  EXPECT_LT(read_pixel(plain, x, y).rgb[1], 100);
  EXPECT_GT(read_pixel(lifted, x, y).rgb[1], 200);  // white above the bar
}

TEST(WritePlotPng, DrawsBandsLinesAndLogAxes) {
  PlotSpec spec;
  spec.log_x = true;
  Series s;
  s.label = "mean with 95% CI";
  s.style = SeriesStyle::kLineMarkers;
  for (int i = 0; i < 10; ++i) {
    s.x.push_back(std::pow(10.0, i * 0.3 - 2));
    s.y.push_back(0.1 + 0.01 * i);
    s.y_low.push_back(0.08 + 0.01 * i);
    s.y_high.push_back(0.12 + 0.01 * i);
  }
  spec.series.push_back(s);
  const std::string path = temp_png("band");
  write_plot_png(spec, path);
  EXPECT_TRUE(std::filesystem::exists(path));
}

TEST(WritePlotPng, RejectsInconsistentSeries) {
  PlotSpec spec;
  EXPECT_THROW(write_plot_png(spec, temp_png("empty")), core::Error);
  Series s;
  s.x = {1, 2};
  s.y = {1};
  spec.series.push_back(s);
  EXPECT_THROW(write_plot_png(spec, temp_png("mismatch")), core::Error);
  spec.series[0].y = {std::nan(""), std::nan("")};
  EXPECT_THROW(write_plot_png(spec, temp_png("nan")), core::Error);
}

TEST(WritePlotPng, UnwritablePathNamesIt) {
  PlotSpec spec;
  Series s;
  s.x = {1, 2};
  s.y = {1, 2};
  spec.series.push_back(s);
  try {
    write_plot_png(spec, "/nonexistent-dir/plot.png");
    FAIL();
  } catch (const core::FileError& e) {
    EXPECT_EQ(e.path(), "/nonexistent-dir/plot.png");
  }
}

}  // namespace
}  // namespace sceneflow::viz
