#include "sceneflow/ops/knn.hpp"

#include "ops/cpu/knn_kernel.hpp"
#include "ops/tensor_expectations.hpp"
#include "support/reference_point_ops.hpp"
#include "support/synthetic_clouds.hpp"

#include <gtest/gtest.h>

#include <functional>

namespace sceneflow::ops {
namespace {

using test::expect_equal;
using KnnFn = std::function<std::tuple<at::Tensor, at::Tensor>(const at::Tensor&, const at::Tensor&, std::int64_t)>;

// Distances are computed with the same formula in the same dtype, so they must match exactly too.
template <class T>
void expect_matches_reference(const KnnFn& fn, const at::Tensor& query, const at::Tensor& ref, std::int64_t k) {
  const auto [dist2, idx] = fn(query, ref, k);
  const auto [ref_dist2, ref_idx] = test::reference_knn<T>(query, ref, k);
  expect_equal(idx, ref_idx);
  expect_equal(dist2, ref_dist2);
}

const KnnFn kPublic = [](const at::Tensor& q, const at::Tensor& r, std::int64_t k) { return knn(q, r, k); };
const KnnFn kBruteForce = &detail::knn_cpu_brute_force;
const KnnFn kKdTree = &detail::knn_cpu_kd_tree;

TEST(Knn, BruteForceMatchesReferenceFloat32Batched) {
  const auto query = test::uniform_cloud(3, 90, 1, at::kFloat);
  const auto ref = test::uniform_cloud(3, 200, 2, at::kFloat);
  expect_matches_reference<float>(kBruteForce, query, ref, 8);
}

TEST(Knn, KdTreeMatchesReferenceFloat64) {
  const auto query = test::uniform_cloud(2, 150, 3, at::kDouble);
  const auto ref = test::uniform_cloud(2, 900, 4, at::kDouble);
  expect_matches_reference<double>(kKdTree, query, ref, 16);
}

TEST(Knn, KdTreeMatchesReferenceFloat32SingleCloud) {
  const auto query = test::uniform_cloud(1, 300, 5, at::kFloat);
  const auto ref = test::uniform_cloud(1, 2000, 6, at::kFloat);
  expect_matches_reference<float>(kKdTree, query, ref, 3);
}

TEST(Knn, TiesGoToTheLowerIndexInBothStrategies) {
  // Points on a 4^3 grid with 1500 draws: every query has many neighbours at exactly equal distances.
  const auto ref = test::grid_cloud(2, 1500, 4, 7, at::kFloat);
  const auto query = test::grid_cloud(2, 120, 4, 8, at::kFloat);
  expect_matches_reference<float>(kBruteForce, query, ref, 10);
  expect_matches_reference<float>(kKdTree, query, ref, 10);
}

TEST(Knn, HandComputedTieOrder) {
  // Query at the origin; indices 2 and 0 are both at squared distance 1, index 1 at 4.
  const auto ref = at::tensor({1.F, 0.F, 0.F, 2.F, 0.F, 0.F, 0.F, -1.F, 0.F}).view({1, 3, 3});
  const auto query = at::zeros({1, 1, 3});
  for (const auto& fn : {kPublic, kBruteForce, kKdTree}) {
    const auto [dist2, idx] = fn(query, ref, 3);
    expect_equal(idx, at::tensor({0L, 2L, 1L}).view({1, 1, 3}));
    expect_equal(dist2, at::tensor({1.F, 1.F, 4.F}).view({1, 1, 3}));
  }
}

TEST(Knn, LargeCloudUsesKdTreeAndAgreesWithBruteForce) {
  EXPECT_TRUE(detail::knn_cpu_uses_kd_tree(120000, 120000, 3));
  EXPECT_FALSE(detail::knn_cpu_uses_kd_tree(100, 100, 8));
  EXPECT_FALSE(detail::knn_cpu_uses_kd_tree(64, 20000, 8));
  EXPECT_TRUE(detail::knn_cpu_uses_kd_tree(64, 4096, 64));
  const auto ref = test::uniform_cloud(1, 20000, 9, at::kFloat);
  const auto query = test::uniform_cloud(1, 300, 10, at::kFloat);
  const auto [d_tree, i_tree] = detail::knn_cpu_kd_tree(query, ref, 4);
  const auto [d_brute, i_brute] = detail::knn_cpu_brute_force(query, ref, 4);
  expect_equal(i_tree, i_brute);
  expect_equal(d_tree, d_brute);
}

TEST(Knn, FewerRefPointsThanKRepeatTheFarthest) {
  const auto ref = test::uniform_cloud(2, 5, 11, at::kFloat);
  const auto query = test::uniform_cloud(2, 7, 12, at::kFloat);
  for (const auto& fn : {kPublic, kBruteForce, kKdTree}) {
    expect_matches_reference<float>(fn, query, ref, 8);
    const auto [dist2, idx] = fn(query, ref, 8);
    EXPECT_TRUE(at::equal(idx.narrow(2, 5, 3), idx.narrow(2, 4, 1).expand({2, 7, 3})));
  }
}

TEST(Knn, SingleRefPointFillsEverySlot) {
  const auto ref = at::ones({1, 1, 3}, at::kDouble);
  const auto query = at::zeros({1, 2, 3}, at::kDouble);
  const auto [dist2, idx] = knn(query, ref, 4);
  expect_equal(idx, at::zeros({1, 2, 4}, at::kLong));
  expect_equal(dist2, at::full({1, 2, 4}, 3.0, at::kDouble));
}

TEST(Knn, DuplicateRefPointsComeInIndexOrder) {
  const auto ref = at::full({1, 40, 3}, 2.0F);
  const auto query = at::zeros({1, 3, 3});
  for (const auto& fn : {kBruteForce, kKdTree}) {
    const auto [dist2, idx] = fn(query, ref, 5);
    expect_equal(idx, at::arange(5, at::kLong).view({1, 1, 5}).expand({1, 3, 5}).contiguous());
  }
}

TEST(Knn, HugeCoordinatesMatchReference) {
  const auto ref = test::uniform_cloud(2, 1500, 13, at::kFloat, 30, 30, 3, 1e4);
  const auto query = test::uniform_cloud(2, 100, 14, at::kFloat, 30, 30, 3, 1e4);
  expect_matches_reference<float>(kBruteForce, query, ref, 3);
  expect_matches_reference<float>(kKdTree, query, ref, 3);
}

TEST(Knn, NonContiguousInputsMatchReference) {
  const auto ref = test::uniform_cloud(2, 1200, 15, at::kFloat);
  const auto query = test::uniform_cloud(2, 80, 16, at::kFloat);
  ASSERT_FALSE(test::non_contiguous(ref).is_contiguous());
  const auto [dist2, idx] = knn(test::non_contiguous(query), test::non_contiguous(ref), 6);
  const auto [ref_dist2, ref_idx] = test::reference_knn<float>(query, ref, 6);
  expect_equal(idx, ref_idx);
  expect_equal(dist2, ref_dist2);
}

TEST(Knn, ReturnsDistancesWithoutGradient) {
  const auto ref = test::uniform_cloud(1, 20, 17, at::kDouble).set_requires_grad(true);
  const auto query = test::uniform_cloud(1, 4, 18, at::kDouble).set_requires_grad(true);
  const auto [dist2, idx] = knn(query, ref, 2);
  EXPECT_FALSE(dist2.requires_grad());
  EXPECT_FALSE(idx.requires_grad());
}

TEST(Knn, EmptyInputsGiveEmptyOutputs) {
  const auto [d_b, i_b] = knn(at::zeros({0, 4, 3}), at::zeros({0, 5, 3}), 2);
  EXPECT_EQ(d_b.sizes(), (at::IntArrayRef{0, 4, 2}));
  EXPECT_EQ(i_b.scalar_type(), at::kLong);
  const auto [d_m, i_m] = knn(at::zeros({2, 0, 3}), at::zeros({2, 5, 3}), 2);
  EXPECT_EQ(i_m.sizes(), (at::IntArrayRef{2, 0, 2}));
  const auto [d_n, i_n] = knn(at::zeros({2, 4, 3}), at::zeros({2, 0, 3}), 2);
  EXPECT_EQ(d_n.sizes(), (at::IntArrayRef{2, 4, 0}));
  EXPECT_EQ(i_n.sizes(), (at::IntArrayRef{2, 4, 0}));
}

}  // namespace
}  // namespace sceneflow::ops
