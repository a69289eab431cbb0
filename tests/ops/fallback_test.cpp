// The ATen-only fallbacks run on devices without a kernel. Here they are checked on CPU against the CPU kernels,
// both by calling them directly and by emptying the CPU slot so that the public ops (autograd included) take the
// fallback path.

#include "sceneflow/ops/point_ops.hpp"

#include "ops/op_kernels.hpp"
#include "ops/tensor_expectations.hpp"
#include "support/gradcheck.hpp"
#include "support/synthetic_clouds.hpp"

#include <gtest/gtest.h>

namespace sceneflow::ops::detail {
namespace {

using test::expect_close;
using test::expect_equal;

/// Empties the CPU slot of a table for the lifetime of the guard.
template <class Fn>
class WithoutCpuKernel {
 public:
  explicit WithoutCpuKernel(KernelTable<Fn>& table) : table_(table), saved_(table.find(c10::DeviceType::CPU)) {
    table_.set(c10::DeviceType::CPU, nullptr);
  }
  ~WithoutCpuKernel() { table_.set(c10::DeviceType::CPU, saved_); }
  WithoutCpuKernel(const WithoutCpuKernel&) = delete;
  WithoutCpuKernel& operator=(const WithoutCpuKernel&) = delete;

 private:
  KernelTable<Fn>& table_;
  Fn* saved_;
};

TEST(AtenFallback, FarthestPointSampleMatchesCpuKernel) {
  for (const auto dtype : {at::kFloat, at::kDouble}) {
    const auto xyz = test::uniform_cloud(2, 300, 1, dtype);
    const auto cpu = farthest_point_sample_kernels().find(c10::DeviceType::CPU);
    expect_equal(aten_fallback::farthest_point_sample(xyz, 80), cpu(xyz, 80));
  }
  const auto grid = test::grid_cloud(2, 200, 4, 2, at::kFloat);
  expect_equal(aten_fallback::farthest_point_sample(grid, 90), ops::farthest_point_sample(grid, 90));
}

TEST(AtenFallback, BallQueryMatchesCpuKernel) {
  for (const auto dtype : {at::kFloat, at::kDouble}) {
    const auto xyz = test::grid_cloud(2, 300, 6, 3, dtype);
    const auto centres = test::grid_cloud(2, 40, 6, 4, dtype);  // grid centres: many points exactly at r = 2
    const auto [idx, count] = aten_fallback::ball_query(xyz, centres, 2.0, 8);
    const auto [cpu_idx, cpu_count] = ops::ball_query(xyz, centres, 2.0, 8);
    expect_equal(idx, cpu_idx);
    expect_equal(count, cpu_count);
  }
  // nsample larger than N exercises the padding path.
  const auto few = test::uniform_cloud(1, 3, 5, at::kFloat, 1, 1, 1);
  const auto [idx, count] = aten_fallback::ball_query(few, few, 0.6, 5);
  const auto [cpu_idx, cpu_count] = ops::ball_query(few, few, 0.6, 5);
  expect_equal(idx, cpu_idx);
  expect_equal(count, cpu_count);
}

TEST(AtenFallback, KnnMatchesCpuKernelIncludingTiesAndSmallN) {
  for (const auto dtype : {at::kFloat, at::kDouble}) {
    const auto ref = test::grid_cloud(2, 400, 4, 6, dtype);
    const auto query = test::grid_cloud(2, 50, 4, 7, dtype);
    const auto [d, i] = aten_fallback::knn(query, ref, 9);
    const auto [cpu_d, cpu_i] = ops::knn(query, ref, 9);
    expect_equal(i, cpu_i);
    expect_equal(d, cpu_d);
  }
  const auto ref = test::uniform_cloud(1, 4, 8, at::kFloat);
  const auto [d, i] = aten_fallback::knn(ref, ref, 6);
  const auto [cpu_d, cpu_i] = ops::knn(ref, ref, 6);
  expect_equal(i, cpu_i);
  expect_equal(d, cpu_d);
}

TEST(AtenFallback, GatherForwardAndBackwardMatchCpuKernels) {
  const auto features = test::uniform_features(2, 20, 5, 9, at::kDouble);
  const auto idx = test::random_indices({2, 30}, 20, 10);
  const auto grad = test::uniform_features(2, 30, 5, 11, at::kDouble);
  const auto cpu = gather_points_kernels().find(c10::DeviceType::CPU);
  const auto cpu_backward = gather_points_backward_kernels().find(c10::DeviceType::CPU);
  expect_equal(aten_fallback::gather_points(features, idx), cpu(features, idx));
  expect_close(aten_fallback::gather_points_backward(grad, idx, 20), cpu_backward(grad, idx, 20), 1e-12, 1e-12);
}

TEST(AtenFallback, ThreeInterpolateForwardAndBackwardMatchCpuKernels) {
  const auto features = test::uniform_features(2, 20, 6, 12, at::kFloat);
  const auto idx = test::random_indices({2, 15, 3}, 20, 13);
  const auto weight = test::uniform_features(2, 15, 3, 14, at::kFloat).abs();
  const auto grad = test::uniform_features(2, 15, 6, 15, at::kFloat);
  const auto cpu = three_interpolate_kernels().find(c10::DeviceType::CPU);
  const auto cpu_backward = three_interpolate_backward_kernels().find(c10::DeviceType::CPU);
  expect_close(aten_fallback::three_interpolate(features, idx, weight), cpu(features, idx, weight), 1e-6, 1e-6);
  expect_close(aten_fallback::three_interpolate_backward(grad, idx, weight, 20), cpu_backward(grad, idx, weight, 20),
               1e-5, 1e-6);
}

TEST(AtenFallback, InverseDistanceWeightsMatchCpuKernel) {
  // Includes a zero distance (clamped at 1e-10) and rows with one, two and three neighbours.
  const auto cpu = inverse_distance_weights_kernels().find(c10::DeviceType::CPU);
  for (const std::int64_t k : {1, 2, 3}) {
    auto dist2 = test::uniform_features(2, 30, k, 22 + static_cast<std::uint32_t>(k), at::kDouble).abs();
    dist2[0][0][0] = 0.0;
    expect_close(aten_fallback::inverse_distance_weights(dist2), cpu(dist2), 1e-12, 1e-12);
  }
}

TEST(AtenFallback, PublicOpsTakeTheFallbackWhenTheDeviceHasNoKernel) {
  const auto xyz = test::uniform_cloud(2, 100, 16, at::kDouble, 3, 3, 3);
  const auto features = test::uniform_features(2, 100, 4, 17, at::kDouble);
  const auto expected_fps = ops::farthest_point_sample(xyz, 30);
  const auto [expected_d, expected_i] = ops::knn(xyz.narrow(1, 0, 20), xyz, 5);
  const auto expected_interp = ops::three_interpolate(xyz.narrow(1, 0, 20), xyz, features);
  {
    WithoutCpuKernel<FarthestPointSampleKernel> no_fps(farthest_point_sample_kernels());
    WithoutCpuKernel<KnnKernel> no_knn(knn_kernels());
    WithoutCpuKernel<ThreeInterpolateKernel> no_interp(three_interpolate_kernels());
    WithoutCpuKernel<InverseDistanceWeightsKernel> no_weights(inverse_distance_weights_kernels());
    expect_equal(ops::farthest_point_sample(xyz, 30), expected_fps);
    const auto [d, i] = ops::knn(xyz.narrow(1, 0, 20), xyz, 5);
    expect_equal(i, expected_i);
    expect_equal(d, expected_d);
    expect_close(ops::three_interpolate(xyz.narrow(1, 0, 20), xyz, features), expected_interp, 1e-12, 1e-12);
  }
  EXPECT_NE(knn_kernels().find(c10::DeviceType::CPU), nullptr);
}

TEST(AtenFallback, FallbackBackwardGivesCorrectGradients) {
  WithoutCpuKernel<GatherPointsKernel> no_gather(gather_points_kernels());
  WithoutCpuKernel<GatherPointsBackwardKernel> no_gather_backward(gather_points_backward_kernels());
  WithoutCpuKernel<ThreeInterpolateBackwardKernel> no_interp_backward(three_interpolate_backward_kernels());
  const auto features = test::uniform_features(2, 6, 3, 18, at::kDouble);
  const auto idx = test::random_indices({2, 4, 3}, 6, 19);
  const auto grouped =
      test::numeric_gradcheck([&](const at::Tensor& f) { return ops::group_points(f, idx); }, features);
  EXPECT_LT(grouped.max_abs_error, 1e-7);
  const auto targets = test::uniform_cloud(2, 5, 20, at::kDouble, 2, 2, 2);
  const auto sources = test::uniform_cloud(2, 6, 21, at::kDouble, 2, 2, 2);
  const auto interpolated = test::numeric_gradcheck(
      [&](const at::Tensor& f) { return ops::three_interpolate(targets, sources, f); }, features);
  EXPECT_LT(interpolated.max_abs_error, 1e-7);
}

}  // namespace
}  // namespace sceneflow::ops::detail
