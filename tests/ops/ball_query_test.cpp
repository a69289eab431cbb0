#include "sceneflow/ops/ball_query.hpp"

#include "ops/tensor_expectations.hpp"
#include "support/reference_point_ops.hpp"
#include "support/synthetic_clouds.hpp"

#include <gtest/gtest.h>

namespace sceneflow::ops {
namespace {

using test::expect_equal;

template <class T>
void expect_matches_reference(const at::Tensor& xyz, const at::Tensor& centres, double radius, std::int64_t ns) {
  const auto [idx, count] = ball_query(xyz, centres, radius, ns);
  const auto [ref_idx, ref_count] = test::reference_ball_query<T>(xyz.contiguous(), centres.contiguous(), radius, ns);
  expect_equal(idx, ref_idx);
  expect_equal(count, ref_count);
}

TEST(BallQuery, MatchesReferenceFloat32Batched) {
  const auto xyz = test::uniform_cloud(3, 600, 1, at::kFloat, 5, 5, 1);
  const auto centres = test::uniform_cloud(3, 70, 2, at::kFloat, 5, 5, 1);
  expect_matches_reference<float>(xyz, centres, 0.5, 16);
}

TEST(BallQuery, MatchesReferenceFloat64SingleCloud) {
  const auto xyz = test::uniform_cloud(1, 400, 3, at::kDouble, 5, 5, 1);
  const auto centres = test::uniform_cloud(1, 33, 4, at::kDouble, 5, 5, 1);
  expect_matches_reference<double>(xyz, centres, 0.8, 8);
}

TEST(BallQuery, PointsExactlyOnTheSphereAreExcluded) {
  // Centre at the origin, radius 1: the point at distance exactly 1 is out, the one at 0.5 and the centre in.
  const auto xyz = at::tensor({0.F, 0.F, 0.F, 1.F, 0.F, 0.F, 0.5F, 0.F, 0.F}).view({1, 3, 3});
  const auto centres = at::zeros({1, 1, 3});
  const auto [idx, count] = ball_query(xyz, centres, 1.0, 4);
  expect_equal(idx, at::tensor({0L, 2L, 0L, 0L}).view({1, 1, 4}));
  expect_equal(count, at::tensor({2L}).view({1, 1}));
}

TEST(BallQuery, UnusedSlotsRepeatTheFirstNeighbour) {
  const auto xyz = at::tensor({9.F, 9.F, 9.F, 0.1F, 0.F, 0.F, 0.2F, 0.F, 0.F}).view({1, 3, 3});
  const auto [idx, count] = ball_query(xyz, at::zeros({1, 1, 3}), 1.0, 5);
  expect_equal(idx, at::tensor({1L, 2L, 1L, 1L, 1L}).view({1, 1, 5}));
  expect_equal(count, at::tensor({2L}).view({1, 1}));
}

TEST(BallQuery, CentreWithoutNeighbourGetsIndexZero) {
  const auto xyz = test::uniform_cloud(1, 50, 5, at::kFloat, 1, 1, 1);
  const auto centres = at::full({1, 2, 3}, 100.0F);
  const auto [idx, count] = ball_query(xyz, centres, 0.5, 4);
  expect_equal(idx, at::zeros({1, 2, 4}, at::kLong));
  expect_equal(count, at::zeros({1, 2}, at::kLong));
}

TEST(BallQuery, CountStopsAtNsample) {
  const auto xyz = at::zeros({1, 10, 3});  // ten duplicates of the centre
  const auto [idx, count] = ball_query(xyz, at::zeros({1, 1, 3}), 0.1, 4);
  expect_equal(idx, at::arange(4, at::kLong).view({1, 1, 4}));
  expect_equal(count, at::tensor({4L}).view({1, 1}));
}

TEST(BallQuery, GridTiesAndHugeCoordinatesMatchReference) {
  const auto grid = test::grid_cloud(2, 300, 6, 7, at::kFloat);
  expect_matches_reference<float>(grid, grid.narrow(1, 0, 40), 2.0, 16);  // many points at exactly r
  const auto far = test::uniform_cloud(2, 300, 8, at::kFloat, 5, 5, 1, 1e4);
  expect_matches_reference<float>(far, far.narrow(1, 10, 30), 1.0, 16);
}

TEST(BallQuery, NonContiguousInputsMatchReference) {
  const auto xyz = test::uniform_cloud(2, 300, 9, at::kFloat, 4, 4, 1);
  const auto centres = test::uniform_cloud(2, 20, 10, at::kFloat, 4, 4, 1);
  ASSERT_FALSE(test::non_contiguous(xyz).is_contiguous());
  expect_matches_reference<float>(test::non_contiguous(xyz), test::non_contiguous(centres), 0.7, 8);
}

TEST(BallQuery, EmptyInputsGiveEmptyOutputs) {
  const auto [idx_b, count_b] = ball_query(at::zeros({0, 5, 3}), at::zeros({0, 2, 3}), 1.0, 4);
  EXPECT_EQ(idx_b.sizes(), (at::IntArrayRef{0, 2, 4}));
  EXPECT_EQ(count_b.sizes(), (at::IntArrayRef{0, 2}));
  const auto [idx_m, count_m] = ball_query(at::zeros({2, 5, 3}), at::zeros({2, 0, 3}), 1.0, 4);
  EXPECT_EQ(idx_m.sizes(), (at::IntArrayRef{2, 0, 4}));
  EXPECT_EQ(count_m.sizes(), (at::IntArrayRef{2, 0}));
  const auto [idx_n, count_n] = ball_query(at::zeros({2, 0, 3}), at::zeros({2, 3, 3}), 1.0, 4);
  EXPECT_EQ(idx_n.sizes(), (at::IntArrayRef{2, 3, 0}));
  expect_equal(count_n, at::zeros({2, 3}, at::kLong));
}

}  // namespace
}  // namespace sceneflow::ops
