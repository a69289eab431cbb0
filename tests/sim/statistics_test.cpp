#include "sceneflow/sim/statistics.hpp"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

namespace sceneflow::sim {
namespace {

core::FramePair pair_with(const std::vector<float>& flow_x, const std::vector<int>& ground, const std::vector<int>& moving) {
  core::FramePair p;
  const auto n = static_cast<Eigen::Index>(flow_x.size());
  p.pos1 = core::Points::Zero(n, 3);
  p.pos2 = core::Points::Zero(2, 3);
  core::Points f = core::Points::Zero(n, 3);
  for (Eigen::Index i = 0; i < n; ++i) {
    f(i, 0) = flow_x[static_cast<std::size_t>(i)];
    p.pos1(i, 2) = ground[static_cast<std::size_t>(i)] ? -1.7f : 0.5f;
  }
  p.flow = f;
  p.labels["ground"] = std::vector<std::int32_t>(ground.begin(), ground.end());
  p.labels["moving"] = std::vector<std::int32_t>(moving.begin(), moving.end());
  p.labels["occluded"] = std::vector<std::int32_t>(static_cast<std::size_t>(n), 0);
  p.labels["occluded"][0] = 1;
  return p;
}

TEST(Statistics, CountsPercentilesAndFractionsMatchHandComputedValues) {
  StatisticsAccumulator acc;
  // Non-ground flows 0.1 .. 1.0 (10 points), plus two ground points with flow 5.
  std::vector<float> fx;
  std::vector<int> g, m;
  for (int k = 1; k <= 10; ++k) {
    fx.push_back(0.1f * k);
    g.push_back(0);
    m.push_back(k > 7 ? 1 : 0);
  }
  fx.push_back(5);
  fx.push_back(5);
  g.push_back(1);
  g.push_back(1);
  m.push_back(0);
  m.push_back(0);
  acc.add(pair_with(fx, g, m));
  const SummaryStatistics s = acc.summary();
  EXPECT_EQ(s.pairs, 1);
  EXPECT_DOUBLE_EQ(s.mean_points, 12);
  EXPECT_DOUBLE_EQ(s.mean_nonground_points, 10);
  EXPECT_DOUBLE_EQ(s.mean_above_threshold_points, 10);
  EXPECT_NEAR(s.flow_p50, 0.5, 0.0011);  // 5th of 10 sorted values
  EXPECT_NEAR(s.flow_p90, 0.9, 0.0011);
  EXPECT_NEAR(s.flow_p99, 1.0, 0.0011);
  EXPECT_NEAR(s.flow_max, 1.0, 1e-6);
  EXPECT_NEAR(s.flow_mean, 0.55, 1e-6);
  EXPECT_DOUBLE_EQ(s.moving_fraction, 0.3);
  EXPECT_DOUBLE_EQ(s.occluded_fraction, 1.0 / 12);
}

TEST(Statistics, MergeEqualsAddingEverythingToOne) {
  const core::FramePair a = pair_with({0.2f, 0.4f, 3.0f}, {0, 0, 1}, {1, 0, 0});
  const core::FramePair b = pair_with({1.2f, 0.7f}, {0, 0}, {0, 1});
  StatisticsAccumulator all, left, right;
  all.add(a);
  all.add(b);
  left.add(a);
  right.add(b);
  right.merge(left);
  EXPECT_EQ(right.summary().to_json(), all.summary().to_json());
  EXPECT_DOUBLE_EQ(all.summary().min_nonground_points, 2);
  EXPECT_DOUBLE_EQ(all.summary().max_nonground_points, 2);
}

TEST(Statistics, UnlabeledPairsReportMissingFractions) {
  core::FramePair p;
  p.pos1 = core::Points::Zero(4, 3);
  p.pos2 = core::Points::Zero(4, 3);
  StatisticsAccumulator acc;
  acc.add(p);
  EXPECT_DOUBLE_EQ(acc.summary().moving_fraction, -1);
  EXPECT_DOUBLE_EQ(acc.summary().occluded_fraction, -1);
  EXPECT_DOUBLE_EQ(acc.summary().mean_nonground_points, 4);
}

}  // namespace
}  // namespace sceneflow::sim
