#include "sceneflow/ops/group_points.hpp"

#include "ops/tensor_expectations.hpp"
#include "support/gradcheck.hpp"
#include "support/reference_point_ops.hpp"
#include "support/synthetic_clouds.hpp"

#include <gtest/gtest.h>

namespace sceneflow::ops {
namespace {

using test::expect_equal;

TEST(GroupPoints, MatchesReferenceFloat32Batched) {
  const auto features = test::uniform_features(3, 60, 9, 1, at::kFloat);
  const auto idx = test::random_indices({3, 20, 16}, 60, 2);
  const auto out = group_points(features, idx);
  EXPECT_EQ(out.sizes(), (at::IntArrayRef{3, 20, 16, 9}));
  expect_equal(out, test::reference_gather<float>(features, idx));
}

TEST(GroupPoints, MatchesReferenceFloat64SingleCloud) {
  const auto features = test::uniform_features(1, 10, 4, 3, at::kDouble);
  const auto idx = test::random_indices({1, 7, 5}, 10, 4);
  expect_equal(group_points(features, idx), test::reference_gather<double>(features, idx));
}

TEST(GroupPoints, NonContiguousInputsMatchReference) {
  const auto features = test::uniform_features(2, 30, 6, 5, at::kFloat);
  const auto idx = test::random_indices({2, 8, 4}, 30, 6);
  ASSERT_FALSE(test::non_contiguous(idx).is_contiguous());
  expect_equal(group_points(test::non_contiguous(features), test::non_contiguous(idx)),
               test::reference_gather<float>(features, idx));
}

TEST(GroupPoints, GradientMatchesFiniteDifferences) {
  const auto features = test::uniform_features(2, 5, 3, 7, at::kDouble);
  const auto idx = test::random_indices({2, 4, 3}, 5, 8);
  const auto result = test::numeric_gradcheck([&](const at::Tensor& f) { return group_points(f, idx); }, features);
  EXPECT_LT(result.max_abs_error, 1e-7);
  EXPECT_GT(result.max_abs_grad, 0.1);
}

TEST(GroupPoints, DuplicateIndicesAccumulateGradients) {
  const auto features = at::zeros({1, 2, 1}, at::kDouble).set_requires_grad(true);
  const auto idx = at::tensor({1L, 1L, 0L, 1L}).view({1, 2, 2});
  group_points(features, idx).sum().backward();
  expect_equal(features.grad(), at::tensor({1.0, 3.0}, at::kDouble).view({1, 2, 1}));
}

TEST(GroupPoints, EmptyInputsGiveEmptyOutputs) {
  EXPECT_EQ(group_points(at::zeros({2, 4, 3}), at::zeros({2, 0, 5}, at::kLong)).sizes(), (at::IntArrayRef{2, 0, 5, 3}));
  EXPECT_EQ(group_points(at::zeros({0, 4, 3}), at::zeros({0, 2, 5}, at::kLong)).sizes(), (at::IntArrayRef{0, 2, 5, 3}));
  EXPECT_EQ(group_points(at::zeros({2, 4, 3}), at::zeros({2, 3, 0}, at::kLong)).sizes(), (at::IntArrayRef{2, 3, 0, 3}));
}

}  // namespace
}  // namespace sceneflow::ops
