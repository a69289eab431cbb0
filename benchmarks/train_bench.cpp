// Training throughput at the paper's configuration (FlowNet3D defaults, B = 8, N = 2048): one supervised
// step and one self-supervised step (forward, reverse pass, backward, Adam), and the data loader's time to
// prepare one batch from KITTI-sized pair files (read + ground removal + window sampling), uncached and
// cached, so the two can be compared: the loader is a bottleneck only if a batch takes longer than a step.
//
//   build-*/benchmarks/train_bench --benchmark_min_time=1

#include <ATen/ATen.h>
#include <ATen/Parallel.h>
#include <benchmark/benchmark.h>
#include <torch/optim/adam.h>
#include <unistd.h>

#include <filesystem>
#include <random>

#include "sceneflow/io/scene_flow_npz.hpp"
#include "sceneflow/nn/allocator.hpp"
#include "sceneflow/nn/flownet3d.hpp"
#include "sceneflow/train/batch.hpp"
#include "sceneflow/train/step_losses.hpp"

namespace {

using namespace sceneflow;
namespace fs = std::filesystem;

constexpr std::int64_t kBatch = 8;
constexpr std::int64_t kPoints = 2048;

void configure_runtime() {
  static const bool done = [] {
    nn::configure_allocator();
    nn::configure_threads(2);
    return true;
  }();
  (void)done;
}

// A KITTI-sized pair: 16k points over a 40 m street slab plus 4k ground points, frame 2 moved by 0.8 m.
core::FramePair street_pair(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(-20.f, 20.f), h(-1.3f, 2.f), noise(-0.03f, 0.03f);
  const std::int64_t n = 16000, ground = 4000;
  core::FramePair pair;
  pair.pos1.resize(n + ground, 3);
  for (std::int64_t i = 0; i < n + ground; ++i) pair.pos1.row(i) << u(rng), u(rng), i < n ? h(rng) : -1.7f;
  pair.flow = core::Points::Zero(n + ground, 3);
  pair.flow->col(0).setConstant(0.8f);
  pair.pos2 = pair.pos1 + *pair.flow;
  for (std::int64_t i = 0; i < n + ground; ++i)
    pair.pos2.row(i) += Eigen::RowVector3f(noise(rng), noise(rng), noise(rng));
  pair.labels["ground"].assign(static_cast<std::size_t>(n + ground), 0);
  for (std::int64_t i = n; i < n + ground; ++i) pair.labels["ground"][static_cast<std::size_t>(i)] = 1;
  pair.labels2["ground"] = pair.labels["ground"];
  return pair;
}

train::Batch random_batch(std::uint32_t seed, bool labeled) {
  at::manual_seed(seed);
  train::Batch b;
  b.pos1 = at::rand({kBatch, kPoints, 3}) * at::tensor({40.f, 40.f, 3.f}) - at::tensor({20.f, 20.f, 1.5f});
  b.pos2 = b.pos1 + at::tensor({0.8f, 0.f, 0.f}) + 0.03f * at::randn({kBatch, kPoints, 3});
  b.labeled = at::full({kBatch}, labeled, at::kBool);
  if (labeled) b.flow = (b.pos2 - b.pos1).contiguous();
  return b;
}

void run_steps(benchmark::State& state, train::ObjectiveType type) {
  configure_runtime();
  nn::FlowNet3D model{nn::FlowNet3DOptions()};
  model->train();
  torch::optim::Adam adam(model->parameters(), torch::optim::AdamOptions(1e-4));
  train::ObjectiveConfig objective;
  objective.type = type;
  const train::Batch batch = random_batch(1, type == train::ObjectiveType::kSupervised);
  const c10::Device cpu(c10::kCPU);
  for (auto _ : state) {
    adam.zero_grad();
    train::StepLosses losses = train::compute_losses(model, batch, objective, cpu);
    losses.total.backward();
    adam.step();
    benchmark::DoNotOptimize(losses.total.item<float>());
  }
  state.counters["pairs_per_s"] =
      benchmark::Counter(static_cast<double>(kBatch), benchmark::Counter::kIsIterationInvariantRate);
}

void BM_SupervisedStep(benchmark::State& state) { run_steps(state, train::ObjectiveType::kSupervised); }
void BM_SelfSupervisedStep(benchmark::State& state) { run_steps(state, train::ObjectiveType::kSelfSupervised); }
BENCHMARK(BM_SupervisedStep)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(5);
BENCHMARK(BM_SelfSupervisedStep)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(5);

// The loader's work for one batch, on the thread that calls it (the trainer runs data.workers of these
// beside the step). Arg: 0 = every pair read from disk, 1 = pairs cached after ground removal.
void BM_LoaderBatch(benchmark::State& state) {
  configure_runtime();
  static const fs::path dir = [] {
    const fs::path d = fs::temp_directory_path() / ("sceneflow_train_bench_" + std::to_string(::getpid()));
    fs::create_directories(d);
    for (int i = 0; i < 16; ++i) {
      io::write_kitti_sceneflow((d / (std::to_string(100 + i) + ".npz")).string(),
                                street_pair(static_cast<std::uint64_t>(i)));
    }
    return d;
  }();
  train::DataSource source;
  source.path = dir.string();
  const train::PairDataset dataset = train::PairDataset::open({source}, false, "data.train");
  train::DataConfig data;
  data.num_points = kPoints;
  data.ground.method = data::GroundRemoval::kLabels;
  data.cache_size = state.range(0) == 0 ? 0 : 1000;
  const train::ExampleSource examples(dataset, data, 0.5);
  train::ObjectiveConfig objective;
  std::int64_t step = 1;
  if (state.range(0) == 1) {
    for (std::int64_t s = 1; s <= 2; ++s) examples.batch(train::training_plan(s, kBatch, dataset, 0, objective), s);
  }
  for (auto _ : state) {
    const train::Batch b = examples.batch(train::training_plan(step, kBatch, dataset, 0, objective), step);
    benchmark::DoNotOptimize(b.pos1.data_ptr<float>());
    ++step;
  }
}
BENCHMARK(BM_LoaderBatch)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
