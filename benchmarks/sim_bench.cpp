// Simulator speed: ray casting (rays/s), sweeps (sweeps/s), labeled pairs of
// each dataset preset (pairs/s), with each preset's summary statistics as
// counters. Fixed seeds throughout.
//
//   build/benchmarks/sim_bench --benchmark_counters_tabular=true

#include <ATen/Parallel.h>
#include <benchmark/benchmark.h>

#include "sceneflow/sim/dataset.hpp"
#include "sceneflow/sim/ground_truth.hpp"
#include "sceneflow/sim/lidar.hpp"
#include "sceneflow/sim/statistics.hpp"
#include "sceneflow/sim/world.hpp"

namespace {

using namespace sceneflow;

std::size_t primitive_count(const sim::World& w) {
  std::size_t n = 0;
  for (const sim::WorldObject& o : w.objects) n += o.shapes.size();
  return n;
}

// A 120,000-ray sweep (64 beams x 1875 azimuth steps of 0.192 deg) against a
// default driving world of a few hundred primitives plus the height field.
void BM_RayCast120kSweep(benchmark::State& state) {
  at::set_num_threads(static_cast<int>(state.range(0)));
  const sim::World world = sim::generate_world(sim::WorldConfig{}, 1);
  sim::SensorConfig sensor = sim::lidar_preset("hdl64");
  sensor.azimuth_step_deg = 360.0 / 1875.0;
  const sim::RayCaster snapshot = world.snapshot(0.0);
  const Eigen::Isometry3d pose = world.sensor_pose(0.0, sensor.mount_height_m);
  std::int64_t points = 0;
  for (auto _ : state) {
    const sim::Sweep s = sim::cast_sweep(world, snapshot, sensor, pose, 0.0, 3);
    points = s.size();
    benchmark::DoNotOptimize(s.points.data());
  }
  state.SetItemsProcessed(state.iterations() * sensor.rays_per_sweep());
  state.counters["rays"] = static_cast<double>(sensor.rays_per_sweep());
  state.counters["returns"] = static_cast<double>(points);
  state.counters["primitives"] = static_cast<double>(primitive_count(world));
  state.counters["sweeps/s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_RayCast120kSweep)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// One preset sweep including the world snapshot (sweeps/s, rays/s).
void BM_PresetSweep(benchmark::State& state) {
  at::set_num_threads(static_cast<int>(state.range(1)));
  const sim::World world = sim::generate_world(sim::WorldConfig{}, 2);
  const sim::SensorConfig sensor = sim::lidar_preset(state.range(0) == 64 ? "hdl64" : "hdl32");
  for (auto _ : state) {
    const sim::Sweep s = sim::cast_sweep(world, sensor, 0.0, 4);
    benchmark::DoNotOptimize(s.points.data());
  }
  state.SetItemsProcessed(state.iterations() * sensor.rays_per_sweep());
  state.counters["sweeps/s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_PresetSweep)->ArgsProduct({{64, 32}, {1, 2}})->ArgNames({"beams", "threads"})->Unit(benchmark::kMillisecond)->UseRealTime();

// A full 360-degree labeled pair: two sweeps, flow, occlusion rays.
void BM_SimulatePairHdl64(benchmark::State& state) {
  at::set_num_threads(static_cast<int>(state.range(0)));
  const sim::World world = sim::generate_world(sim::WorldConfig{}, 3);
  const sim::SensorConfig sensor = sim::lidar_preset("hdl64");
  for (auto _ : state) {
    const core::FramePair p = sim::simulate_pair(world, sensor, 0.0, 0.1, 5);
    benchmark::DoNotOptimize(p.pos1.data());
  }
  state.counters["pairs/s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SimulatePairHdl64)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_GenerateWorld(benchmark::State& state) {
  std::uint64_t seed = 0;
  for (auto _ : state) {
    const sim::World w = sim::generate_world(sim::WorldConfig{}, seed++);
    benchmark::DoNotOptimize(w.objects.data());
  }
}
BENCHMARK(BM_GenerateWorld)->Unit(benchmark::kMillisecond);

// make_scene of a preset, one scene per iteration (scene i of "train"),
// single-threaded as write_dataset runs each scene; the counters summarise
// the scenes generated.
void preset_scenes(benchmark::State& state, sim::DatasetPreset preset) {
  at::set_num_threads(1);
  sim::DatasetSpec spec = sim::DatasetSpec::defaults(preset);
  spec.train = 1000000;
  sim::StatisticsAccumulator stats;
  std::int64_t i = 0;
  for (auto _ : state) {
    const core::FramePair p = sim::make_scene(spec, "train", i++);
    state.PauseTiming();
    stats.add(p);
    state.ResumeTiming();
  }
  const sim::SummaryStatistics s = stats.summary();
  state.counters["pairs/s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["points"] = s.mean_points;
  state.counters["nonground"] = s.mean_nonground_points;
  state.counters["above_-1.4m"] = s.mean_above_threshold_points;
  state.counters["flow_p50_m"] = s.flow_p50;
  state.counters["flow_p90_m"] = s.flow_p90;
  state.counters["flow_p99_m"] = s.flow_p99;
  state.counters["moving"] = s.moving_fraction;
  state.counters["occluded"] = s.occluded_fraction;
}
void BM_KittiLikeScene(benchmark::State& state) { preset_scenes(state, sim::DatasetPreset::kKittiLike); }
void BM_NuscenesLikePair(benchmark::State& state) { preset_scenes(state, sim::DatasetPreset::kNuscenesLike); }
void BM_FlyingPair(benchmark::State& state) { preset_scenes(state, sim::DatasetPreset::kFlying); }
BENCHMARK(BM_KittiLikeScene)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(20);
BENCHMARK(BM_NuscenesLikePair)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(20);
BENCHMARK(BM_FlyingPair)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(20);

// A nuscenes-like sequence of 20 sweeps and its 19 labeled pairs.
void BM_NuscenesLikeSequence(benchmark::State& state) {
  at::set_num_threads(1);
  const sim::DatasetSpec spec = sim::DatasetSpec::defaults(sim::DatasetPreset::kNuscenesLike);
  std::int64_t i = 0;
  for (auto _ : state) {
    const sim::SimulatedSequence seq = sim::make_sequence(spec, "train", i++ % spec.train);
    benchmark::DoNotOptimize(seq.sweeps.data());
  }
  state.counters["sweeps/s"] =
      benchmark::Counter(static_cast<double>(state.iterations() * spec.sweeps), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_NuscenesLikeSequence)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(5);

}  // namespace
