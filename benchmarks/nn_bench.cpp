// FlowNet3D speed at the paper's input size (N = 2048 points per frame): inference at B = 1 and B = 8, and a
// supervised training step (forward, backward, Adam) at B = 8. Reported per frame pair, with peak RSS.
//
//   build-*/benchmarks/nn_bench --benchmark_min_time=3

#include <ATen/ATen.h>
#include <ATen/Parallel.h>
#include <benchmark/benchmark.h>
#include <torch/optim/adam.h>

#include <fstream>
#include <random>
#include <string>

#include "sceneflow/nn/allocator.hpp"
#include "sceneflow/nn/flownet3d.hpp"

namespace {

using namespace sceneflow;

constexpr std::int64_t kPoints = 2048;

// Allocator tuning and thread setup as the CLI does it: 2 LibTorch threads, BLAS pinned to 1.
void configure_runtime() {
  static const bool done = [] {
    nn::configure_allocator();
    nn::configure_threads(2);
    return true;
  }();
  (void)done;
}

// A street-like pair: points over 40 m x 40 m x 3 m, frame 2 moved by 0.5 m plus noise.
std::pair<at::Tensor, at::Tensor> make_pair(std::int64_t batch, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> ux(-20.f, 20.f), uz(-1.5f, 1.5f), noise(-0.05f, 0.05f);
  at::Tensor pos1 = at::empty({batch, kPoints, 3}), pos2 = at::empty({batch, kPoints, 3});
  float* p1 = pos1.data_ptr<float>();
  float* p2 = pos2.data_ptr<float>();
  for (std::int64_t i = 0; i < batch * kPoints; ++i) {
    p1[3 * i] = ux(rng), p1[3 * i + 1] = ux(rng), p1[3 * i + 2] = uz(rng);
    p2[3 * i] = p1[3 * i] + 0.5f + noise(rng), p2[3 * i + 1] = p1[3 * i + 1] + noise(rng);
    p2[3 * i + 2] = p1[3 * i + 2] + noise(rng);
  }
  return {pos1, pos2};
}

// Peak resident set since the last reset_peak_rss(), in MiB (VmHWM).
double peak_rss_mib() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("VmHWM:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;
  }
  return 0.0;
}

void reset_peak_rss() { std::ofstream("/proc/self/clear_refs") << "5"; }

void per_pair_counters(benchmark::State& state, std::int64_t batch) {
  state.counters["ms_per_pair"] = benchmark::Counter(static_cast<double>(batch) / 1000.0,
                                                     benchmark::Counter::kIsIterationInvariantRate |
                                                         benchmark::Counter::kInvert);
  state.counters["peak_rss_MiB"] = peak_rss_mib();
}

void BM_FlowNet3DForward(benchmark::State& state) {
  configure_runtime();
  const std::int64_t batch = state.range(0);
  nn::FlowNet3D model;
  model->eval();
  auto [pos1, pos2] = make_pair(batch, 1);
  at::NoGradGuard no_grad;
  model->forward(pos1, pos2);  // warm-up outside the peak measurement
  reset_peak_rss();
  for (auto _ : state) {
    at::Tensor flow = model->forward(pos1, pos2);
    benchmark::DoNotOptimize(flow.data_ptr<float>());
  }
  per_pair_counters(state, batch);
}
BENCHMARK(BM_FlowNet3DForward)->Arg(1)->Arg(8)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_FlowNet3DTrainStep(benchmark::State& state) {
  configure_runtime();
  const std::int64_t batch = state.range(0);
  nn::FlowNet3D model;
  model->train();
  torch::optim::Adam adam(model->parameters(), torch::optim::AdamOptions(1e-4));
  auto [pos1, pos2] = make_pair(batch, 2);
  const at::Tensor target = pos2 - pos1;
  auto step = [&] {
    adam.zero_grad();
    const at::Tensor loss = (model->forward(pos1, pos2) - target).pow(2).sum(2).mean();
    loss.backward();
    adam.step();
    return loss;
  };
  step();
  reset_peak_rss();
  for (auto _ : state) benchmark::DoNotOptimize(step().item<float>());
  per_pair_counters(state, batch);
}
BENCHMARK(BM_FlowNet3DTrainStep)->Arg(8)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
