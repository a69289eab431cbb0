#include "sceneflow/viz/viewer.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <string>

#include "sceneflow/core/error.hpp"

namespace sceneflow::viz {
namespace {

namespace fs = std::filesystem;

std::string b64(const std::string& s) {
  return base64_encode(reinterpret_cast<const std::uint8_t*>(s.data()), s.size());
}

// Assets with the page's three markers and modules that say who they are.
ViewerAssets fake_assets() {
  ViewerAssets a;
  a.page = "<title><!--sceneflow:title--></title><!--sceneflow:data--><!--sceneflow:modules-->";
  a.app = "import * as THREE from 'three'; /* app */";
  a.three = "export const REVISION = '170';";
  a.orbit_controls = "export class OrbitControls {}";
  return a;
}

ViewerFrame random_frame(std::int64_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(-40.f, 40.f);
  ViewerFrame f;
  f.name = "scene";
  f.pos1.resize(n, 3);
  f.pos2.resize(n + 1, 3);
  for (std::int64_t i = 0; i < n; ++i) f.pos1.row(i) << u(rng), u(rng), u(rng) * 0.1f;
  for (std::int64_t i = 0; i <= n; ++i) f.pos2.row(i) << u(rng), u(rng), u(rng) * 0.1f;
  f.ground_truth = core::Points::Constant(n, 3, 0.25f);
  f.predictions.push_back({"prediction", core::Points::Constant(n, 3, 0.2f)});
  return f;
}

TEST(Base64, MatchesRfc4648TestVectors) {
  EXPECT_EQ(b64(""), "");
  EXPECT_EQ(b64("f"), "Zg==");
  EXPECT_EQ(b64("fo"), "Zm8=");
  EXPECT_EQ(b64("foo"), "Zm9v");
  EXPECT_EQ(b64("foob"), "Zm9vYg==");
  EXPECT_EQ(b64("fooba"), "Zm9vYmE=");
  EXPECT_EQ(b64("foobar"), "Zm9vYmFy");
  const std::uint8_t high[] = {0xff, 0xfe, 0xfd};
  EXPECT_EQ(base64_encode(high, 3), "//79");
}

TEST(QuantisePoints, RoundTripsWithinHalfAStep) {
  const ViewerFrame f = random_frame(500, 3);
  const QuantisedPoints q = quantise_points(f.pos1);
  ASSERT_EQ(q.values.size(), 1500u);
  EXPECT_NEAR(q.scale, 40.f / 32767.f, 1e-5f);
  for (Eigen::Index i = 0; i < f.pos1.rows(); ++i) {
    for (int c = 0; c < 3; ++c) {
      const float back = q.offset[c] + q.scale * q.values[static_cast<std::size_t>(i) * 3 + c];
      EXPECT_NEAR(back, f.pos1(i, c), 0.5f * q.scale + 1e-5f);
    }
  }
}

TEST(QuantisePoints, ConstantAndEmptyCloudsHaveAUsableStep) {
  const QuantisedPoints constant = quantise_points(core::Points::Constant(4, 3, 2.5f));
  EXPECT_GT(constant.scale, 0.f);
  EXPECT_FLOAT_EQ(constant.offset[0], 2.5f);
  for (const auto v : constant.values) EXPECT_EQ(v, 0);
  EXPECT_TRUE(quantise_points(core::Points(0, 3)).values.empty());
}

TEST(QuantisePoints, RejectsNonFiniteValues) {
  core::Points p = core::Points::Zero(3, 3);
  p(1, 2) = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(quantise_points(p), core::Error);
}

TEST(ViewerHtml, EmbedsModulesDataAndTitleInPlaceOfTheMarkers) {
  ViewerOptions o;
  o.title = "a <b> & c";
  const std::string page = viewer_html({random_frame(20, 1)}, o, fake_assets());
  EXPECT_EQ(page.find("<!--sceneflow:"), std::string::npos);
  EXPECT_NE(page.find("<title>a &lt;b&gt; &amp; c</title>"), std::string::npos);
  EXPECT_NE(page.find("data-specifier=\"three\" data-encoding=\"text\">export const REVISION"), std::string::npos);
  EXPECT_NE(page.find("data-specifier=\"sceneflow-viewer\""), std::string::npos);
  EXPECT_NE(page.find("id=\"sceneflow-data\""), std::string::npos);
  EXPECT_NE(page.find("\"n1\":20"), std::string::npos);
  EXPECT_NE(page.find("\"n2\":21"), std::string::npos);
}

TEST(ViewerHtml, ModuleThatWouldEndItsScriptBlockGoesInAsBase64) {
  ViewerAssets a = fake_assets();
  a.app = "const s = '</SCRIPT>';";
  const std::string page = viewer_html({random_frame(5, 1)}, {}, a);
  EXPECT_NE(page.find("data-encoding=\"base64\">" + b64(a.app)), std::string::npos);
  EXPECT_EQ(page.find("</SCRIPT>"), std::string::npos);
}

TEST(ViewerHtml, NamesInTheDataCannotCloseTheDataBlock) {
  ViewerFrame f = random_frame(5, 1);
  f.name = "</script><script>alert(1)</script>";
  const std::string page = viewer_html({f}, {}, fake_assets());
  EXPECT_EQ(page.find("alert(1)</script>"), std::string::npos);
  EXPECT_NE(page.find("\\u003c/script>\\u003cscript>alert(1)"), std::string::npos);
}

TEST(ViewerHtml, RejectsNoFramesMismatchedFlowAndNonFinitePoints) {
  EXPECT_THROW(viewer_html({}, {}, fake_assets()), core::Error);
  ViewerFrame short_flow = random_frame(10, 2);
  short_flow.predictions[0].flow = core::Points::Zero(9, 3);
  try {
    viewer_html({short_flow}, {}, fake_assets());
    FAIL() << "expected an error";
  } catch (const core::Error& e) {
    EXPECT_NE(std::string(e.what()).find("'prediction' has 9 rows but frame t has 10"), std::string::npos) << e.what();
  }
  ViewerFrame nan = random_frame(10, 2);
  nan.pos2(3, 0) = std::numeric_limits<float>::infinity();
  EXPECT_THROW(viewer_html({nan}, {}, fake_assets()), core::Error);
}

TEST(FindViewerAssets, ReadsTheInstalledLayoutAndNamesTheFoldersSearchedWhenNoneHasThem) {
  const fs::path root = fs::path(::testing::TempDir()) / "sceneflow_viewer_assets";
  fs::remove_all(root);
  fs::create_directories(root / "installed" / "three");
  fs::create_directories(root / "empty");
  const std::pair<const char*, const char*> files[] = {{"viewer.html", "page"},
                                                       {"viewer.js", "app"},
                                                       {"three/three.module.min.js", "three"},
                                                       {"three/OrbitControls.js", "orbit"}};
  for (const auto& [name, text] : files) std::ofstream(root / "installed" / name) << text;
  const ViewerAssets a = find_viewer_assets({(root / "empty").string(), (root / "installed").string()});
  EXPECT_EQ(a.page, "page");
  EXPECT_EQ(a.app, "app");
  EXPECT_EQ(a.three, "three");
  EXPECT_EQ(a.orbit_controls, "orbit");
  EXPECT_EQ(a.source, (root / "installed").string());
  try {
    find_viewer_assets({(root / "empty").string()});
    FAIL() << "expected an error";
  } catch (const core::Error& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find((root / "empty").string()), std::string::npos) << message;
    EXPECT_NE(message.find("scripts/setup.sh"), std::string::npos) << message;
    EXPECT_EQ(message.find('\n'), std::string::npos);
  }
}

}  // namespace
}  // namespace sceneflow::viz
