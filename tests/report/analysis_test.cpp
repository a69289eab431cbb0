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

}  // namespace
}  // namespace sceneflow::report
