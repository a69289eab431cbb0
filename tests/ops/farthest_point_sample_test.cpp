#include "sceneflow/ops/farthest_point_sample.hpp"

#include "ops/tensor_expectations.hpp"
#include "support/reference_point_ops.hpp"
#include "support/synthetic_clouds.hpp"

#include <gtest/gtest.h>

namespace sceneflow::ops {
namespace {

using test::expect_equal;

TEST(FarthestPointSample, MatchesReferenceFloat32Batched) {
  const auto xyz = test::uniform_cloud(3, 500, 1, at::kFloat);
  expect_equal(farthest_point_sample(xyz, 120), test::reference_fps<float>(xyz, 120));
}

TEST(FarthestPointSample, MatchesReferenceFloat64SingleCloud) {
  const auto xyz = test::uniform_cloud(1, 300, 2, at::kDouble);
  expect_equal(farthest_point_sample(xyz, 64), test::reference_fps<double>(xyz, 64));
}

TEST(FarthestPointSample, TiesGoToTheLowestIndex) {
  // From index 0 at x=0, indices 1 and 2 are both at distance 2; index 1 wins, then 2 (at 4 from 1), then 3.
  const auto xyz = at::tensor({0.0F, 0.F, 0.F, 2.F, 0.F, 0.F, -2.F, 0.F, 0.F, 1.F, 0.F, 0.F}).view({1, 4, 3});
  expect_equal(farthest_point_sample(xyz, 4), at::tensor({0L, 1L, 2L, 3L}).view({1, 4}));
}

TEST(FarthestPointSample, GridTiesMatchReference) {
  const auto xyz = test::grid_cloud(2, 400, 5, 3, at::kFloat);  // 125 cells, so many duplicates and ties
  expect_equal(farthest_point_sample(xyz, 200), test::reference_fps<float>(xyz, 200));
}

TEST(FarthestPointSample, MoreSamplesThanPointsRepeatsIndexZero) {
  const auto xyz = test::uniform_cloud(2, 5, 4, at::kFloat);
  const auto idx = farthest_point_sample(xyz, 9);
  expect_equal(idx, test::reference_fps<float>(xyz, 9));
  for (std::int64_t b = 0; b < 2; ++b) {
    EXPECT_TRUE(at::equal(std::get<0>(idx[b].narrow(0, 0, 5).sort()), at::arange(5, at::kLong)));
    EXPECT_TRUE(at::equal(idx[b].narrow(0, 5, 4), at::zeros({4}, at::kLong)));
  }
}

TEST(FarthestPointSample, OnlyDuplicatesLeftRepeatsIndexZero) {
  // Points 0 and 2 coincide, as do 1 and 3: after the two distinct positions only zero distances remain.
  const auto xyz = at::tensor({0.0, 0., 0., 5., 0., 0., 0., 0., 0., 5., 0., 0.}).view({1, 4, 3});
  expect_equal(farthest_point_sample(xyz, 4), at::tensor({0L, 1L, 0L, 0L}).view({1, 4}));
}

TEST(FarthestPointSample, SinglePointRepeatsIt) {
  const auto xyz = at::ones({1, 1, 3});
  expect_equal(farthest_point_sample(xyz, 3), at::zeros({1, 3}, at::kLong));
}

TEST(FarthestPointSample, HugeCoordinatesMatchReference) {
  const auto xyz = test::uniform_cloud(2, 256, 5, at::kFloat, 30, 30, 3, 1e4);
  expect_equal(farthest_point_sample(xyz, 64), test::reference_fps<float>(xyz, 64));
}

TEST(FarthestPointSample, NonContiguousInputMatchesContiguous) {
  const auto xyz = test::uniform_cloud(2, 200, 6, at::kFloat);
  const auto strided = test::non_contiguous(xyz);
  ASSERT_FALSE(strided.is_contiguous());
  expect_equal(farthest_point_sample(strided, 50), test::reference_fps<float>(xyz, 50));
}

TEST(FarthestPointSample, EmptyInputsGiveEmptyOutputs) {
  EXPECT_EQ(farthest_point_sample(at::zeros({0, 10, 3}), 4).sizes(), (at::IntArrayRef{0, 4}));
  EXPECT_EQ(farthest_point_sample(at::zeros({2, 10, 3}), 0).sizes(), (at::IntArrayRef{2, 0}));
  EXPECT_EQ(farthest_point_sample(at::zeros({2, 0, 3}), 4).sizes(), (at::IntArrayRef{2, 0}));
  EXPECT_EQ(farthest_point_sample(at::zeros({2, 0, 3}), 4).scalar_type(), at::kLong);
}

}  // namespace
}  // namespace sceneflow::ops
