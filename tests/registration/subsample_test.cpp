#include "sceneflow/registration/subsample.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>

namespace sceneflow::registration {
namespace {

TEST(Subsample, DrawsDistinctSortedRowsFromItsSeed) {
  const std::vector<std::int64_t> a = subsample_rows(10000, 700, 3);
  ASSERT_EQ(a.size(), 700u);
  EXPECT_TRUE(std::is_sorted(a.begin(), a.end()));
  EXPECT_EQ(std::adjacent_find(a.begin(), a.end()), a.end());  // no repeats
  EXPECT_GE(a.front(), 0);
  EXPECT_LT(a.back(), 10000);
  EXPECT_EQ(subsample_rows(10000, 700, 3), a);
  EXPECT_NE(subsample_rows(10000, 700, 4), a);
}

TEST(Subsample, KeepsEveryRowOfASmallCloud) {
  EXPECT_EQ(subsample_rows(5, 10).size(), 5u);
  EXPECT_EQ(subsample_rows(5, 0).size(), 5u);
  EXPECT_TRUE(subsample_rows(0, 10).empty());
  const core::Points p = core::Points::Random(5, 3);
  EXPECT_EQ(subsample(p, 5), p);
}

TEST(Subsample, DoesNotAliasWithAPeriodicScanOrder) {
  // Rows cycle through four rings; every fourth row would be one ring. A random subset holds all four alike.
  std::array<int, 4> per_ring{};
  for (const std::int64_t r : subsample_rows(40000, 1000)) ++per_ring[static_cast<std::size_t>(r % 4)];
  for (const int count : per_ring) EXPECT_NEAR(count, 250, 60);
}

TEST(Subsample, PicksTheRowsItNames) {
  core::Points p(100, 3);
  for (Eigen::Index i = 0; i < 100; ++i) p.row(i) << static_cast<float>(i), 0.f, 0.f;
  const core::Points s = subsample(p, 10, 1);
  const std::vector<std::int64_t> rows = subsample_rows(100, 10, 1);
  ASSERT_EQ(s.rows(), 10);
  for (Eigen::Index k = 0; k < 10; ++k) EXPECT_EQ(s(k, 0), static_cast<float>(rows[static_cast<std::size_t>(k)]));
}

}  // namespace
}  // namespace sceneflow::registration
