#include "sceneflow/report/analysis.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "sceneflow/core/error.hpp"

namespace sceneflow::report {
namespace {

TEST(BinnedMean, MeansAndIntervalsMatchHandComputedValues) {
  // Bin [0,1): y = 1, 3 -> mean 2, s = sqrt(2), half-width 1.96*sqrt(2)/sqrt(2) = 1.96.
  // Bin [1,2]: y = 5 (x = 2 lands in the last bin, its upper edge included) -> no interval.
  const BinnedMean b = binned_mean({0.1f, 0.9f, 2.f, 7.f}, {1.f, 3.f, 5.f, 100.f}, {0, 1, 2});
  ASSERT_EQ(b.count, (std::vector<std::int64_t>{2, 1}));
  EXPECT_DOUBLE_EQ(b.mean[0], 2.0);
  EXPECT_NEAR(b.low[0], 2.0 - 1.96, 1e-12);
  EXPECT_NEAR(b.high[0], 2.0 + 1.96, 1e-12);
  EXPECT_DOUBLE_EQ(b.mean[1], 5.0);
  EXPECT_TRUE(std::isnan(b.low[1]));
  EXPECT_DOUBLE_EQ(b.centres[1], 1.5);
}

TEST(BinnedMean, EmptyBinsAreNaNAndBadEdgesThrow) {
  const BinnedMean b = binned_mean({0.5f}, {1.f}, {0, 1, 2});
  EXPECT_TRUE(std::isnan(b.mean[1]));
  EXPECT_THROW(binned_mean({0.5f}, {1.f}, {0, 0}), core::Error);
  EXPECT_THROW(binned_mean({0.5f}, {}, {0, 1}), core::Error);
}

TEST(LogEdges, AreGeometric) {
  const auto e = log_edges(0.01, 100, 4);
  ASSERT_EQ(e.size(), 5u);
  EXPECT_NEAR(e[1], 0.1, 1e-12);
  EXPECT_NEAR(e[3], 10, 1e-9);
  EXPECT_THROW(log_edges(0, 1, 3), core::Error);
}

TEST(HistogramShares, SumToOneInsideTheBins) {
  const auto h = histogram_shares({0.5f, 1.5f, 1.6f, 9.f}, {0, 1, 2});
  EXPECT_DOUBLE_EQ(h[0], 1.0 / 3);
  EXPECT_DOUBLE_EQ(h[1], 2.0 / 3);
}

TEST(LocalDensity, MatchesBruteForceCounts) {
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<float> u(0.f, 0.5f);
  core::Points p(300, 3);
  for (Eigen::Index i = 0; i < p.rows(); ++i) p.row(i) << u(rng), u(rng), u(rng);
  const auto density = local_density(p, 0.1f);
  const double volume = 4.0 / 3.0 * M_PI * 0.001;
  for (Eigen::Index i = 0; i < p.rows(); ++i) {
    int count = 0;
    for (Eigen::Index j = 0; j < p.rows(); ++j) {
      if (j != i && (p.row(i) - p.row(j)).squaredNorm() < 0.01f) ++count;
    }
    EXPECT_NEAR(density[static_cast<std::size_t>(i)] * volume, count, 1e-3) << i;
  }
}

TEST(Quantile, InterpolatesAndSkipsNaN) {
  EXPECT_DOUBLE_EQ(quantile({1, 2, 3, 4}, 0.5), 2.5);
  EXPECT_DOUBLE_EQ(quantile({5, std::nanf("")}, 0.9), 5.0);
  EXPECT_TRUE(std::isnan(quantile({}, 0.5)));
}

TEST(SeedStatistics, MeanAndStandardErrorMatchHandComputedValues) {
  // {1, 2, 3}: mean 2, sample standard deviation 1, standard error 1/√3; the NaN is skipped.
  const SeedStatistics s = seed_statistics({1.0, std::nan(""), 2.0, 3.0});
  EXPECT_EQ(s.n, 3);
  EXPECT_DOUBLE_EQ(s.mean, 2.0);
  EXPECT_NEAR(s.standard_error, 1.0 / std::sqrt(3.0), 1e-12);
  const SeedStatistics one = seed_statistics({0.5});
  EXPECT_EQ(one.n, 1);
  EXPECT_DOUBLE_EQ(one.standard_error, 0.0);
  EXPECT_EQ(seed_statistics({}).n, 0);
}

TEST(CompareSeedMeans, ClearOnlyBeyondTwiceTheLargerStandardError) {
  const SeedStatistics a{2.0, 0.5, 3}, small_se{3.2, 0.1, 3};
  // margin 2 × max(0.5, 0.1) = 1.0: a gap of 1.2 is clear, 0.9 is not.
  const Comparison clear = compare_seed_means(a, small_se);
  EXPECT_EQ(clear.difference, Difference::kLower);
  EXPECT_DOUBLE_EQ(clear.margin, 1.0);
  EXPECT_EQ(compare_seed_means(small_se, a).difference, Difference::kHigher);
  EXPECT_EQ(compare_seed_means(a, {2.9, 0.1, 3}).difference, Difference::kNoClearDifference);
  // A deterministic baseline (one value) against a seeded row: the row's standard error sets the margin.
  EXPECT_EQ(compare_seed_means(a, {2.9, 0.0, 1}).difference, Difference::kNoClearDifference);
  EXPECT_EQ(compare_seed_means(a, {3.1, 0.0, 1}).difference, Difference::kLower);
  // Neither side seeded: the fallback stands in, and says so.
  const Comparison fallback = compare_seed_means({1.0, 0.0, 1}, {1.3, 0.0, 1}, 0.2);
  EXPECT_TRUE(fallback.used_fallback);
  EXPECT_DOUBLE_EQ(fallback.margin, 0.4);
  EXPECT_EQ(fallback.difference, Difference::kNoClearDifference);
  EXPECT_EQ(compare_seed_means({1.0, 0.0, 1}, {1.3, 0.0, 1}).difference, Difference::kLower);
}

}  // namespace
}  // namespace sceneflow::report
