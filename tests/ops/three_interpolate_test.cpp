#include "sceneflow/ops/three_interpolate.hpp"

#include "ops/tensor_expectations.hpp"
#include "support/gradcheck.hpp"
#include "support/reference_point_ops.hpp"
#include "support/synthetic_clouds.hpp"

#include <gtest/gtest.h>

namespace sceneflow::ops {
namespace {

using test::expect_close;

TEST(ThreeInterpolate, MatchesReferenceFloat32Batched) {
  const auto targets = test::uniform_cloud(3, 200, 1, at::kFloat, 5, 5, 1);
  const auto sources = test::uniform_cloud(3, 50, 2, at::kFloat, 5, 5, 1);
  const auto features = test::uniform_features(3, 50, 8, 3, at::kFloat);
  expect_close(three_interpolate(targets, sources, features),
               test::reference_three_interpolate<float>(targets, sources, features), 1e-5, 1e-6);
}

TEST(ThreeInterpolate, MatchesReferenceFloat64OnLargeCloud) {
  // 1500 sources take the kd-tree path of the neighbour search.
  const auto targets = test::uniform_cloud(1, 300, 4, at::kDouble);
  const auto sources = test::uniform_cloud(1, 1500, 5, at::kDouble);
  const auto features = test::uniform_features(1, 1500, 4, 6, at::kDouble);
  expect_close(three_interpolate(targets, sources, features),
               test::reference_three_interpolate<double>(targets, sources, features), 1e-12, 1e-12);
}

TEST(ThreeInterpolate, UsesEuclideanInverseDistanceWeights) {
  // Target at the origin; sources at distances 1, 2, 4 with features 1, 2, 4 and a fourth, farther one.
  // Weights 1/d normalised: (1, 1/2, 1/4) / 1.75, so the value is (1 + 1 + 1) / 1.75.
  const auto sources = at::tensor({1.0, 0., 0., 0., 2., 0., 0., 0., 4., 9., 9., 9.}).view({1, 4, 3});
  const auto features = at::tensor({1.0, 2.0, 4.0, 100.0}).view({1, 4, 1});
  const auto out = three_interpolate(at::zeros({1, 1, 3}, at::kDouble), sources, features);
  EXPECT_NEAR(out.item<double>(), 3.0 / 1.75, 1e-12);
}

TEST(ThreeInterpolate, TargetOnASourceTakesItsFeatures) {
  const auto sources = test::uniform_cloud(1, 10, 7, at::kDouble);
  const auto features = test::uniform_features(1, 10, 3, 8, at::kDouble);
  const auto out = three_interpolate(sources.narrow(1, 4, 1), sources, features);
  expect_close(out, features.narrow(1, 4, 1), 1e-8, 1e-8);
}

TEST(ThreeInterpolate, FewerThanThreeSourcesUseThoseAvailable) {
  const auto targets = test::uniform_cloud(2, 6, 9, at::kFloat);
  const auto one = test::uniform_cloud(2, 1, 10, at::kFloat);
  const auto one_features = test::uniform_features(2, 1, 3, 11, at::kFloat);
  expect_close(three_interpolate(targets, one, one_features), one_features.expand({2, 6, 3}).contiguous(), 1e-6, 1e-6);
  const auto two = test::uniform_cloud(2, 2, 12, at::kFloat);
  const auto two_features = test::uniform_features(2, 2, 3, 13, at::kFloat);
  expect_close(three_interpolate(targets, two, two_features),
               test::reference_three_interpolate<float>(targets, two, two_features), 1e-5, 1e-6);
}

TEST(ThreeInterpolate, NonContiguousAndHugeCoordinatesMatchReference) {
  const auto targets = test::uniform_cloud(2, 100, 14, at::kFloat, 30, 30, 3, 1e4);
  const auto sources = test::uniform_cloud(2, 40, 15, at::kFloat, 30, 30, 3, 1e4);
  const auto features = test::uniform_features(2, 40, 5, 16, at::kFloat);
  expect_close(
      three_interpolate(test::non_contiguous(targets), test::non_contiguous(sources), test::non_contiguous(features)),
      test::reference_three_interpolate<float>(targets, sources, features), 1e-4, 1e-5);
}

TEST(ThreeInterpolate, GradientMatchesFiniteDifferences) {
  const auto targets = test::uniform_cloud(2, 7, 17, at::kDouble, 2, 2, 2);
  const auto sources = test::uniform_cloud(2, 5, 18, at::kDouble, 2, 2, 2);
  const auto features = test::uniform_features(2, 5, 3, 19, at::kDouble);
  const auto result =
      test::numeric_gradcheck([&](const at::Tensor& f) { return three_interpolate(targets, sources, f); }, features);
  EXPECT_LT(result.max_abs_error, 1e-7);
  EXPECT_GT(result.max_abs_grad, 0.1);
}

TEST(ThreeInterpolate, GradientDoesNotFlowToCoordinates) {
  const auto sources = test::uniform_cloud(1, 5, 20, at::kDouble).set_requires_grad(true);
  const auto features = test::uniform_features(1, 5, 2, 21, at::kDouble).set_requires_grad(true);
  three_interpolate(test::uniform_cloud(1, 3, 22, at::kDouble), sources, features).sum().backward();
  EXPECT_FALSE(sources.grad().defined());
  EXPECT_TRUE(features.grad().defined());
}

TEST(ThreeInterpolate, EmptyInputsGiveEmptyOrZeroOutputs) {
  EXPECT_EQ(three_interpolate(at::zeros({0, 4, 3}), at::zeros({0, 5, 3}), at::zeros({0, 5, 2})).sizes(),
            (at::IntArrayRef{0, 4, 2}));
  EXPECT_EQ(three_interpolate(at::zeros({2, 0, 3}), at::zeros({2, 5, 3}), at::zeros({2, 5, 2})).sizes(),
            (at::IntArrayRef{2, 0, 2}));
  const auto no_sources = three_interpolate(at::ones({2, 4, 3}), at::zeros({2, 0, 3}), at::zeros({2, 0, 2}));
  test::expect_equal(no_sources, at::zeros({2, 4, 2}));
}

}  // namespace
}  // namespace sceneflow::ops
