#include "sceneflow/sim/statistics.hpp"

#include <ATen/Parallel.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fmt/core.h>
#include <mutex>
#include <nlohmann/json.hpp>

#include "sceneflow/core/error.hpp"
#include "sceneflow/io/atomic_file.hpp"
#include "sceneflow/io/flyingthings_npz.hpp"
#include "sceneflow/io/scene_flow_npz.hpp"
#include "sceneflow/sim/dataset.hpp"

namespace sceneflow::sim {

namespace {
constexpr double kBin = 0.001;
constexpr std::size_t kBins = 100000;  // up to 100 m
}  // namespace

nlohmann::json SummaryStatistics::to_json() const {
  nlohmann::json j;
  j["pairs"] = pairs;
  j["mean_points"] = mean_points;
  j["mean_nonground_points"] = mean_nonground_points;
  j["min_nonground_points"] = min_nonground_points;
  j["max_nonground_points"] = max_nonground_points;
  j["mean_points_above_minus_1_4m"] = mean_above_threshold_points;
  j["flow_magnitude_m"] = {{"p50", flow_p50}, {"p90", flow_p90}, {"p99", flow_p99}, {"max", flow_max}, {"mean", flow_mean}};
  j["moving_fraction"] = moving_fraction;
  j["occluded_fraction"] = occluded_fraction;
  return j;
}

StatisticsAccumulator::StatisticsAccumulator() : histogram_(kBins + 1, 0) {}

void StatisticsAccumulator::add(const core::FramePair& pair) {
  const std::int64_t n = pair.pos1.rows();
  const auto ground = pair.labels.find("ground");
  const auto moving = pair.labels.find("moving");
  const auto occluded = pair.labels.find("occluded");
  const auto valid = pair.labels.find("valid");
  auto label = [&](const auto& it, std::int64_t i) {
    return it->second.size() == static_cast<std::size_t>(n) && it->second[static_cast<std::size_t>(i)] != 0;
  };
  std::int64_t nonground = 0, above = 0;
  for (std::int64_t i = 0; i < n; ++i) {
    const bool is_ground = ground != pair.labels.end() && label(ground, i);
    if (pair.pos1(i, 2) > kGroundHeightThreshold) ++above;
    if (occluded != pair.labels.end()) {
      ++occluded_total_;
      occluded_ += label(occluded, i) ? 1 : 0;
    } else if (valid != pair.labels.end()) {
      ++occluded_total_;
      occluded_ += label(valid, i) ? 0 : 1;
    }
    if (is_ground) continue;
    ++nonground;
    if (moving != pair.labels.end()) {
      ++moving_total_;
      moving_ += label(moving, i) ? 1 : 0;
    }
    if (pair.flow) {
      const double m = pair.flow->row(i).cast<double>().norm();
      if (!std::isfinite(m)) continue;
      ++flow_count_;
      flow_sum_um_ += std::llround(m * 1e6);
      flow_max_ = std::max(flow_max_, m);
      histogram_[std::min(kBins, static_cast<std::size_t>(m / kBin))] += 1;
    }
  }
  min_nonground_ = pairs_ == 0 ? nonground : std::min(min_nonground_, nonground);
  max_nonground_ = pairs_ == 0 ? nonground : std::max(max_nonground_, nonground);
  ++pairs_;
  points_ += n;
  nonground_ += nonground;
  above_ += above;
}

void StatisticsAccumulator::merge(const StatisticsAccumulator& o) {
  if (o.pairs_ == 0) return;
  min_nonground_ = pairs_ == 0 ? o.min_nonground_ : std::min(min_nonground_, o.min_nonground_);
  max_nonground_ = pairs_ == 0 ? o.max_nonground_ : std::max(max_nonground_, o.max_nonground_);
  pairs_ += o.pairs_;
  points_ += o.points_;
  nonground_ += o.nonground_;
  above_ += o.above_;
  flow_count_ += o.flow_count_;
  flow_sum_um_ += o.flow_sum_um_;
  flow_max_ = std::max(flow_max_, o.flow_max_);
  for (std::size_t b = 0; b < histogram_.size(); ++b) histogram_[b] += o.histogram_[b];
  moving_ += o.moving_;
  moving_total_ += o.moving_total_;
  occluded_ += o.occluded_;
  occluded_total_ += o.occluded_total_;
}

double StatisticsAccumulator::percentile(double q) const {
  if (flow_count_ == 0) return 0.0;
  const auto target = static_cast<std::int64_t>(std::ceil(q * static_cast<double>(flow_count_)));
  std::int64_t seen = 0;
  for (std::size_t b = 0; b < histogram_.size(); ++b) {
    seen += histogram_[b];
    if (seen >= std::max<std::int64_t>(target, 1)) return b == kBins ? flow_max_ : (static_cast<double>(b) + 0.5) * kBin;
  }
  return flow_max_;
}

SummaryStatistics StatisticsAccumulator::summary() const {
  SummaryStatistics s;
  s.pairs = pairs_;
  if (pairs_ == 0) return s;
  const double p = static_cast<double>(pairs_);
  s.mean_points = static_cast<double>(points_) / p;
  s.mean_nonground_points = static_cast<double>(nonground_) / p;
  s.min_nonground_points = static_cast<double>(min_nonground_);
  s.max_nonground_points = static_cast<double>(max_nonground_);
  s.mean_above_threshold_points = static_cast<double>(above_) / p;
  s.flow_p50 = percentile(0.5);
  s.flow_p90 = percentile(0.9);
  s.flow_p99 = percentile(0.99);
  s.flow_max = flow_max_;
  s.flow_mean = flow_count_ ? static_cast<double>(flow_sum_um_) * 1e-6 / static_cast<double>(flow_count_) : 0.0;
  s.moving_fraction = moving_total_ ? static_cast<double>(moving_) / static_cast<double>(moving_total_) : -1.0;
  s.occluded_fraction = occluded_total_ ? static_cast<double>(occluded_) / static_cast<double>(occluded_total_) : -1.0;
  return s;
}

SummaryStatistics simulated_statistics(const DatasetSpec& base, std::int64_t scenes,
                                       const core::ProgressCallback& progress) {
  if (scenes < 1) throw core::ConfigError("scenes", fmt::format("must be >= 1, got {}", scenes));
  DatasetSpec spec = base;
  spec.train = scenes;
  spec.validate();
  StatisticsAccumulator total;
  std::mutex mutex;
  std::int64_t done = 0;
  at::parallel_for(0, scenes, 1, [&](std::int64_t begin, std::int64_t end) {
    StatisticsAccumulator local;
    for (std::int64_t i = begin; i < end; ++i) {
      local.add(make_scene(spec, "train", i));
      std::lock_guard<std::mutex> lock(mutex);
      ++done;
      if (progress) progress(done, scenes);
    }
    std::lock_guard<std::mutex> lock(mutex);
    total.merge(local);
  });
  return total.summary();
}

SummaryStatistics dataset_statistics(const std::string& directory, const core::ProgressCallback& progress) {
  namespace fs = std::filesystem;
  const std::string manifest_path = (fs::path(directory) / "manifest.json").string();
  const std::vector<std::uint8_t> bytes = io::read_file_bytes(manifest_path);
  nlohmann::json manifest;
  try {
    manifest = nlohmann::json::parse(bytes.begin(), bytes.end());
  } catch (const nlohmann::json::exception& e) {
    throw core::FileError(manifest_path, std::string("invalid JSON: ") + e.what());
  }
  std::vector<std::string> files;
  std::string preset;
  try {
    preset = manifest.at("preset").get<std::string>();
    for (const auto& [split, entry] : manifest.at("splits").items()) {
      for (const auto& f : entry.at("labeled_files")) files.push_back((fs::path(directory) / f.get<std::string>()).string());
    }
  } catch (const nlohmann::json::exception& e) {
    throw core::FileError(manifest_path, std::string("not a simulator manifest: ") + e.what());
  }
  const bool flying = preset == "flying";
  StatisticsAccumulator acc;
  const auto total = static_cast<std::int64_t>(files.size());
  for (std::int64_t i = 0; i < total; ++i) {
    const std::string& f = files[static_cast<std::size_t>(i)];
    acc.add(flying ? io::read_flyingthings(f) : io::read_kitti_sceneflow(f));
    if (progress) progress(i + 1, total);
  }
  return acc.summary();
}

}  // namespace sceneflow::sim
