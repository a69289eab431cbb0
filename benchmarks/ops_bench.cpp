// Point-op timings at the paper's sizes (B=8, N=2048, FlowNet3D's layer sizes) and at full LiDAR size
// (N=120,000). Run: build/benchmarks/ops_bench --benchmark_min_time=1
// Points are uniform in a 30 x 30 x 3 m box (a LiDAR sweep's extent), drawn from fixed seeds.

#include "sceneflow/ops/point_ops.hpp"

#include "ops/cpu/knn_kernel.hpp"

#include <ATen/ATen.h>
#include <ATen/Parallel.h>
#include <benchmark/benchmark.h>

#include <cstdint>
#include <random>

namespace {

// The target machine has 2 cores; fix the thread count before any benchmark runs.
const bool kTwoThreads = [] {
  at::set_num_threads(2);
  return true;
}();

at::Tensor box_cloud(std::int64_t b, std::int64_t n, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> xy(-15.0F, 15.0F);
  std::uniform_real_distribution<float> z(-1.5F, 1.5F);
  auto out = at::empty({b, n, 3}, at::kFloat);
  auto* p = out.data_ptr<float>();
  for (std::int64_t i = 0; i < b * n; ++i) {
    p[3 * i] = xy(rng);
    p[3 * i + 1] = xy(rng);
    p[3 * i + 2] = z(rng);
  }
  return out;
}

at::Tensor features(std::int64_t b, std::int64_t n, std::int64_t c, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-1.0F, 1.0F);
  auto out = at::empty({b, n, c}, at::kFloat);
  auto* p = out.data_ptr<float>();
  for (std::int64_t i = 0; i < out.numel(); ++i) p[i] = u(rng);
  return out;
}

at::Tensor indices(at::IntArrayRef shape, std::int64_t n, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<std::int64_t> pick(0, n - 1);
  auto out = at::empty(shape, at::kLong);
  auto* p = out.data_ptr<std::int64_t>();
  for (std::int64_t i = 0; i < out.numel(); ++i) p[i] = pick(rng);
  return out;
}

// Args: B, N, M.
void BM_FarthestPointSample(benchmark::State& state) {
  const auto xyz = box_cloud(state.range(0), state.range(1), 1);
  for (auto _ : state) benchmark::DoNotOptimize(sceneflow::ops::farthest_point_sample(xyz, state.range(2)));
}
BENCHMARK(BM_FarthestPointSample)
    ->Args({8, 2048, 1024})
    ->Args({8, 1024, 256})
    ->Args({8, 256, 64})
    ->Args({8, 64, 16})
    ->Unit(benchmark::kMillisecond);

// Args: B, N, M, radius (cm), nsample. Centres are the first M points, as after sampling.
void BM_BallQuery(benchmark::State& state) {
  const auto xyz = box_cloud(state.range(0), state.range(1), 2);
  const auto centres = xyz.narrow(1, 0, state.range(2)).contiguous();
  const double radius = static_cast<double>(state.range(3)) / 100.0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(sceneflow::ops::ball_query(xyz, centres, radius, state.range(4)));
  }
}
BENCHMARK(BM_BallQuery)
    ->Args({8, 2048, 1024, 50, 16})
    ->Args({8, 1024, 256, 100, 16})
    ->Args({8, 256, 256, 500, 64})
    ->Unit(benchmark::kMillisecond);

// Args: B, M (queries), N (reference), k.
void BM_Knn(benchmark::State& state) {
  const auto query = box_cloud(state.range(0), state.range(1), 3);
  const auto ref = box_cloud(state.range(0), state.range(2), 4);
  for (auto _ : state) benchmark::DoNotOptimize(sceneflow::ops::knn(query, ref, state.range(3)));
}
BENCHMARK(BM_Knn)
    ->Args({8, 256, 256, 64})
    ->Args({8, 1024, 256, 8})
    ->Args({8, 2048, 2048, 8})
    ->Args({8, 2048, 2048, 1})
    ->Args({8, 2048, 256, 3})
    ->Args({1, 120000, 120000, 1})
    ->Args({1, 120000, 120000, 3})
    ->Unit(benchmark::kMillisecond);

// The two CPU strategies side by side, to place the brute-force / kd-tree switch. Args: B, M, N, k.
void BM_KnnBruteForce(benchmark::State& state) {
  const auto query = box_cloud(state.range(0), state.range(1), 5);
  const auto ref = box_cloud(state.range(0), state.range(2), 6);
  for (auto _ : state)
    benchmark::DoNotOptimize(sceneflow::ops::detail::knn_cpu_brute_force(query, ref, state.range(3)));
}
void BM_KnnKdTree(benchmark::State& state) {
  const auto query = box_cloud(state.range(0), state.range(1), 5);
  const auto ref = box_cloud(state.range(0), state.range(2), 6);
  for (auto _ : state) benchmark::DoNotOptimize(sceneflow::ops::detail::knn_cpu_kd_tree(query, ref, state.range(3)));
}
void threshold_args(benchmark::internal::Benchmark* b) {
  for (const std::int64_t k : {1, 8, 64}) {
    for (const std::int64_t n : {256, 512, 1024, 2048, 4096}) b->Args({8, n, n, k});
    b->Args({8, 64, 4096, k});
  }
  b->Unit(benchmark::kMillisecond);
}
BENCHMARK(BM_KnnBruteForce)->Apply(threshold_args);
BENCHMARK(BM_KnnKdTree)->Apply(threshold_args);

// Args: B, N, M, C.
void BM_GatherPoints(benchmark::State& state) {
  const auto f = features(state.range(0), state.range(1), state.range(3), 7);
  const auto idx = indices({state.range(0), state.range(2)}, state.range(1), 8);
  for (auto _ : state) benchmark::DoNotOptimize(sceneflow::ops::gather_points(f, idx));
}
BENCHMARK(BM_GatherPoints)->Args({8, 2048, 1024, 3})->Args({8, 2048, 1024, 64})->Unit(benchmark::kMillisecond);

// Args: B, N, M, K, C.
void BM_GroupPoints(benchmark::State& state) {
  const auto f = features(state.range(0), state.range(1), state.range(4), 9);
  const auto idx = indices({state.range(0), state.range(2), state.range(3)}, state.range(1), 10);
  for (auto _ : state) benchmark::DoNotOptimize(sceneflow::ops::group_points(f, idx));
}
BENCHMARK(BM_GroupPoints)->Args({8, 2048, 1024, 16, 64})->Args({8, 2048, 1024, 16, 3})->Unit(benchmark::kMillisecond);

void BM_GroupPointsForwardBackward(benchmark::State& state) {
  const auto f = features(state.range(0), state.range(1), state.range(4), 9).set_requires_grad(true);
  const auto idx = indices({state.range(0), state.range(2), state.range(3)}, state.range(1), 10);
  // A dense upstream gradient, as from the following shared MLP.
  const auto grad = features(state.range(0), state.range(2) * state.range(3), state.range(4), 14)
                        .view({state.range(0), state.range(2), state.range(3), state.range(4)});
  for (auto _ : state) {
    f.mutable_grad().reset();
    sceneflow::ops::group_points(f, idx).backward(grad);
    benchmark::DoNotOptimize(f.grad());
  }
}
BENCHMARK(BM_GroupPointsForwardBackward)->Args({8, 2048, 1024, 16, 64})->Unit(benchmark::kMillisecond);

// Args: B, n (targets), m (sources), C.
void BM_ThreeInterpolate(benchmark::State& state) {
  const auto targets = box_cloud(state.range(0), state.range(1), 11);
  const auto sources = box_cloud(state.range(0), state.range(2), 12);
  const auto f = features(state.range(0), state.range(2), state.range(3), 13);
  for (auto _ : state) benchmark::DoNotOptimize(sceneflow::ops::three_interpolate(targets, sources, f));
}
BENCHMARK(BM_ThreeInterpolate)
    ->Args({8, 2048, 256, 256})
    ->Args({1, 120000, 120000, 64})
    ->Args({1, 120000, 8192, 64})
    ->Unit(benchmark::kMillisecond);

void BM_ThreeInterpolateForwardBackward(benchmark::State& state) {
  const auto targets = box_cloud(state.range(0), state.range(1), 11);
  const auto sources = box_cloud(state.range(0), state.range(2), 12);
  const auto f = features(state.range(0), state.range(2), state.range(3), 13).set_requires_grad(true);
  const auto grad = features(state.range(0), state.range(1), state.range(3), 15);
  for (auto _ : state) {
    f.mutable_grad().reset();
    sceneflow::ops::three_interpolate(targets, sources, f).backward(grad);
    benchmark::DoNotOptimize(f.grad());
  }
}
BENCHMARK(BM_ThreeInterpolateForwardBackward)->Args({8, 2048, 256, 256})->Unit(benchmark::kMillisecond);

}  // namespace
