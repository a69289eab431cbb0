#include "sceneflow/viz/viewer.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>

#include "sceneflow/core/error.hpp"
#include "sceneflow/io/atomic_file.hpp"

namespace sceneflow::viz {

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct AssetFile {
  std::string ViewerAssets::*member;
  std::vector<std::string> candidates;  // source-tree layout first, then the installed one
};

const std::vector<AssetFile>& asset_files() {
  static const std::vector<AssetFile> files = {
      {&ViewerAssets::page, {"viewer/viewer.html", "viewer.html"}},
      {&ViewerAssets::app, {"viewer/viewer.js", "viewer.js"}},
      {&ViewerAssets::three, {"node_modules/three/build/three.module.min.js", "three/three.module.min.js"}},
      {&ViewerAssets::orbit_controls,
       {"node_modules/three/examples/jsm/controls/OrbitControls.js", "three/OrbitControls.js"}},
  };
  return files;
}

std::optional<std::string> read_text(const fs::path& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) return std::nullopt;
  const std::vector<std::uint8_t> bytes = io::read_file_bytes(path.string());
  return std::string(bytes.begin(), bytes.end());
}

bool contains_no_case(const std::string& text, const std::string& needle) {
  const auto it = std::search(text.begin(), text.end(), needle.begin(), needle.end(),
                              [](char a, char b) { return std::tolower(a) == std::tolower(b); });
  return it != text.end();
}

// Raw text inside a <script> element ends at "</script" and "<!--" changes how the parser looks for that end;
// a module holding either goes in as base64.
std::string module_block(const std::string& specifier, const std::string& source) {
  const bool raw = !contains_no_case(source, "</script") && source.find("<!--") == std::string::npos;
  const std::string body =
      raw ? source : base64_encode(reinterpret_cast<const std::uint8_t*>(source.data()), source.size());
  return fmt::format(
             "<script type=\"text/plain\" class=\"sceneflow-module\" data-specifier=\"{}\" data-encoding=\"{}\">",
             specifier, raw ? "text" : "base64") +
         body + "</script>\n";
}

std::string html_escape(const std::string& text) {
  std::string out;
  for (const char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

json encoded(const core::Points& points) {
  const QuantisedPoints q = quantise_points(points);
  return {{"offset", {q.offset[0], q.offset[1], q.offset[2]}},
          {"scale", q.scale},
          {"data", base64_encode(reinterpret_cast<const std::uint8_t*>(q.values.data()), q.values.size() * 2)}};
}

void check_finite(const core::Points& points, const std::string& what) {
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    if (!points.row(i).allFinite()) throw core::Error(fmt::format("{}: row {} is not finite", what, i));
  }
}

std::string replace_once(std::string text, const std::string& marker, const std::string& value) {
  const auto at = text.find(marker);
  if (at == std::string::npos) throw core::Error("viewer.html: marker " + marker + " not found");
  return text.replace(at, marker.size(), value);
}

}  // namespace

ViewerAssets find_viewer_assets(const std::vector<std::string>& folders) {
  std::string searched;
  for (const std::string& folder : folders) {
    if (folder.empty()) continue;
    ViewerAssets assets;
    bool complete = true;
    for (const AssetFile& file : asset_files()) {
      std::optional<std::string> text;
      for (const std::string& candidate : file.candidates) {
        if ((text = read_text(fs::path(folder) / candidate))) break;
      }
      if (!text) {
        complete = false;
        break;
      }
      assets.*file.member = std::move(*text);
    }
    if (complete) {
      assets.source = folder;
      return assets;
    }
    searched += (searched.empty() ? "" : ", ") + folder;
  }
  throw core::Error(
      "the viewer needs three.js (npm's 'three', installed by scripts/setup.sh) and viewer/*; not found in " +
      (searched.empty() ? std::string("any folder") : searched) +
      " (set SCENEFLOW_VIEWER_DIR to a folder that has them)");
}

std::string base64_encode(const std::uint8_t* bytes, std::size_t size) {
  static const char* const kAlphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((size + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < size; i += 3) {
    const std::uint32_t v = (std::uint32_t{bytes[i]} << 16) | (std::uint32_t{bytes[i + 1]} << 8) | bytes[i + 2];
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += kAlphabet[(v >> 6) & 63];
    out += kAlphabet[v & 63];
  }
  if (i < size) {
    const bool two = i + 1 < size;
    const std::uint32_t v = (std::uint32_t{bytes[i]} << 16) | (two ? std::uint32_t{bytes[i + 1]} << 8 : 0u);
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += two ? kAlphabet[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

QuantisedPoints quantise_points(const core::Points& points) {
  QuantisedPoints q;
  check_finite(points, "points");
  float half_range = 0.f;
  for (int c = 0; c < 3 && points.rows() > 0; ++c) {
    const float lo = points.col(c).minCoeff(), hi = points.col(c).maxCoeff();
    q.offset[c] = 0.5f * (lo + hi);
    half_range = std::max(half_range, 0.5f * (hi - lo));
  }
  q.scale = half_range > 0.f ? half_range / 32767.f : 1.f;
  q.values.resize(static_cast<std::size_t>(points.rows()) * 3);
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    for (int c = 0; c < 3; ++c) {
      const float v = std::round((points(i, c) - q.offset[c]) / q.scale);
      q.values[static_cast<std::size_t>(i) * 3 + c] = static_cast<std::int16_t>(std::clamp(v, -32767.f, 32767.f));
    }
  }
  return q;
}

std::string viewer_html(const std::vector<ViewerFrame>& frames, const ViewerOptions& options,
                        const ViewerAssets& assets) {
  if (frames.empty()) throw core::Error("viewer: no pairs to show");
  json data = {{"title", options.title},
               {"arrowCount", options.arrow_count},
               {"errorScale", options.error_scale_m},
               {"frames", json::array()}};
  for (const ViewerFrame& frame : frames) {
    const std::string where = frame.name.empty() ? std::string("pair") : frame.name;
    check_finite(frame.pos1, where + ": frame t");
    check_finite(frame.pos2, where + ": frame t+1");
    json f = {{"name", frame.name},          {"n1", frame.pos1.rows()},     {"n2", frame.pos2.rows()},
              {"pos1", encoded(frame.pos1)}, {"pos2", encoded(frame.pos2)}, {"predictions", json::array()},
              {"groundTruth", nullptr}};
    auto add_flow = [&](const std::string& name, const core::Points& flow) {
      if (flow.rows() != frame.pos1.rows()) {
        throw core::Error(fmt::format("{}: flow '{}' has {} rows but frame t has {} points", where, name, flow.rows(),
                                      frame.pos1.rows()));
      }
      check_finite(flow, where + ": flow '" + name + "'");
      return encoded(flow);
    };
    for (const ViewerFlow& p : frame.predictions) {
      f["predictions"].push_back({{"name", p.name}, {"flow", add_flow(p.name, p.flow)}});
    }
    if (frame.ground_truth) f["groundTruth"] = add_flow("ground truth", *frame.ground_truth);
    data["frames"].push_back(std::move(f));
  }
  // '<' appears only inside JSON strings, where \u003c means the same; no "</script" can end the block early.
  std::string text = data.dump();
  std::string safe;
  safe.reserve(text.size());
  for (const char c : text) {
    if (c == '<') {
      safe += "\\u003c";
    } else {
      safe += c;
    }
  }
  const std::string modules = module_block("three", assets.three) +
                              module_block("three/addons/controls/OrbitControls.js", assets.orbit_controls) +
                              module_block("sceneflow-viewer", assets.app);
  std::string page = replace_once(assets.page, "<!--sceneflow:title-->", html_escape(options.title));
  page = replace_once(page, "<!--sceneflow:modules-->", modules);
  return replace_once(page, "<!--sceneflow:data-->",
                      "<script type=\"application/json\" id=\"sceneflow-data\">" + safe + "</script>");
}

void write_viewer_html(const std::string& path, const std::vector<ViewerFrame>& frames, const ViewerOptions& options,
                       const ViewerAssets& assets) {
  const std::string page = viewer_html(frames, options, assets);
  io::write_file_atomically(path, std::vector<std::uint8_t>(page.begin(), page.end()));
}

}  // namespace sceneflow::viz
