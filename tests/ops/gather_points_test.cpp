#include "sceneflow/ops/gather_points.hpp"

#include "ops/tensor_expectations.hpp"
#include "support/gradcheck.hpp"
#include "support/reference_point_ops.hpp"
#include "support/synthetic_clouds.hpp"

#include <gtest/gtest.h>

namespace sceneflow::ops {
namespace {

using test::expect_equal;

TEST(GatherPoints, MatchesReferenceFloat32Batched) {
  const auto features = test::uniform_features(3, 50, 7, 1, at::kFloat);
  const auto idx = test::random_indices({3, 20}, 50, 2);
  expect_equal(gather_points(features, idx), test::reference_gather<float>(features, idx));
}

TEST(GatherPoints, MatchesReferenceFloat64SingleCloud) {
  const auto features = test::uniform_features(1, 30, 64, 3, at::kDouble);
  const auto idx = test::random_indices({1, 45}, 30, 4);  // more rows than points: duplicates
  expect_equal(gather_points(features, idx), test::reference_gather<double>(features, idx));
}

TEST(GatherPoints, NonContiguousInputsMatchReference) {
  const auto features = test::uniform_features(2, 40, 5, 5, at::kFloat);
  const auto idx = test::random_indices({2, 12}, 40, 6);
  ASSERT_FALSE(test::non_contiguous(features).is_contiguous());
  ASSERT_FALSE(test::non_contiguous(idx).is_contiguous());
  expect_equal(gather_points(test::non_contiguous(features), test::non_contiguous(idx)),
               test::reference_gather<float>(features, idx));
}

TEST(GatherPoints, GradientMatchesFiniteDifferences) {
  const auto features = test::uniform_features(2, 6, 3, 7, at::kDouble);
  const auto idx = test::random_indices({2, 9}, 6, 8);
  const auto result = test::numeric_gradcheck([&](const at::Tensor& f) { return gather_points(f, idx); }, features);
  EXPECT_LT(result.max_abs_error, 1e-7);
  EXPECT_GT(result.max_abs_grad, 0.1);
}

TEST(GatherPoints, DuplicateIndicesAccumulateGradients) {
  const auto features = at::zeros({1, 3, 2}, at::kDouble).set_requires_grad(true);
  const auto idx = at::tensor({0L, 0L, 0L, 1L}).view({1, 4});
  gather_points(features, idx).sum().backward();
  expect_equal(features.grad(), at::tensor({3.0, 3.0, 1.0, 1.0, 0.0, 0.0}, at::kDouble).view({1, 3, 2}));
}

TEST(GatherPoints, EmptyInputsKeepShapeAndGraph) {
  const auto features = at::ones({2, 4, 3}, at::kDouble).set_requires_grad(true);
  const auto out = gather_points(features, at::zeros({2, 0}, at::kLong));
  EXPECT_EQ(out.sizes(), (at::IntArrayRef{2, 0, 3}));
  out.sum().backward();
  expect_equal(features.grad(), at::zeros({2, 4, 3}, at::kDouble));
  EXPECT_EQ(gather_points(at::zeros({0, 4, 3}), at::zeros({0, 5}, at::kLong)).sizes(), (at::IntArrayRef{0, 5, 3}));
  EXPECT_EQ(gather_points(at::zeros({2, 4, 0}), at::zeros({2, 5}, at::kLong)).sizes(), (at::IntArrayRef{2, 5, 0}));
}

}  // namespace
}  // namespace sceneflow::ops
