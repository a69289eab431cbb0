#include "sceneflow/viz/flow_colour.hpp"

#include <gtest/gtest.h>

namespace sceneflow::viz {
namespace {

TEST(HsvToRgb, PrimaryHues) {
  EXPECT_EQ(hsv_to_rgb(0, 1, 1), (Rgb{255, 0, 0}));
  EXPECT_EQ(hsv_to_rgb(120, 1, 1), (Rgb{0, 255, 0}));
  EXPECT_EQ(hsv_to_rgb(240, 1, 1), (Rgb{0, 0, 255}));
  EXPECT_EQ(hsv_to_rgb(-120, 1, 1), (Rgb{0, 0, 255}));
  EXPECT_EQ(hsv_to_rgb(60, 0, 1), (Rgb{255, 255, 255}));
}

TEST(FlowColours, DirectionGivesHueAndMagnitudeSaturation) {
  core::Points flow(3, 3);
  flow << 2, 0, 0,   // forward, largest: pure red
      -0.5f, 0.8660254f, 0,  // at 120 degrees, half of the largest: light green
      0, 0, 0;       // still: white
  const auto c = flow_colours(flow);
  EXPECT_EQ(c[0], (Rgb{255, 0, 0}));
  EXPECT_EQ(c[1][1], 255);
  EXPECT_EQ(c[1][0], c[1][2]);
  EXPECT_NEAR(c[1][0], 255 / 2, 1);  // (1 - 0.5) * 255 of the other channels
  EXPECT_EQ(c[2], (Rgb{255, 255, 255}));
}

}  // namespace
}  // namespace sceneflow::viz
