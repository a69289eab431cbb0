// The label-free pipeline of `sceneflow infer` without a network on a 120k-point 360° pair: RANSAC ground
// removal, ICP ego motion, then the rigid-cluster refinement (--refine clusters). The pair is a kitti-like scene
// cast by a 64-beam sensor at 1875 azimuth steps (120,000 rays) with the whole circle kept.
//
//   build/benchmarks/refine_bench --benchmark_counters_tabular=true

#include <ATen/Parallel.h>
#include <benchmark/benchmark.h>

#include "sceneflow/data/transforms.hpp"
#include "sceneflow/infer/refine.hpp"
#include "sceneflow/sim/dataset.hpp"

namespace {

using namespace sceneflow;

const core::FramePair& sweep_pair() {
  static const core::FramePair pair = [] {
    sim::DatasetSpec spec = sim::DatasetSpec::defaults(sim::DatasetPreset::kKittiLike);
    spec.crop_fov_deg = 360.0;
    spec.sensor.azimuth_step_deg = 360.0 / 1875.0;
    core::FramePair p = sim::make_scene(spec, "test", 0);
    p.labels.clear();  // what a real log gives: no labels, ground found by RANSAC
    p.labels2.clear();
    p.flow.reset();
    return p;
  }();
  return pair;
}

data::GroundRemovalOptions ransac_ground() {
  data::GroundRemovalOptions ground;
  ground.method = data::GroundRemoval::kRansac;
  return ground;
}

void set_counters(benchmark::State& state, const core::FramePair& pair) {
  state.counters["points1"] = static_cast<double>(pair.pos1.rows());
  state.counters["points2"] = static_cast<double>(pair.pos2.rows());
  state.counters["pairs/s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

// Ground removal and ICP ego motion only (`--ego-motion icp`, no refinement).
void BM_RigidEgoMotion120k(benchmark::State& state) {
  at::set_num_threads(static_cast<int>(state.range(0)));
  const core::FramePair& pair = sweep_pair();
  registration::EgoMotionOptions ego;
  ego.source = registration::EgoMotion::kIcp;
  for (auto _ : state) {
    const infer::FlowPrediction p = infer::predict_rigid(pair, ransac_ground(), ego);
    benchmark::DoNotOptimize(p.flow.data());
  }
  set_counters(state, pair);
}
BENCHMARK(BM_RigidEgoMotion120k)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// The whole label-free pipeline: ground, ICP ego motion, clusters with frame-2 hypotheses.
void BM_RigidClusters120k(benchmark::State& state) {
  at::set_num_threads(static_cast<int>(state.range(0)));
  const core::FramePair& pair = sweep_pair();
  registration::EgoMotionOptions ego;
  ego.source = registration::EgoMotion::kIcp;
  infer::RefineOptions refine;
  refine.method = infer::Refinement::kClusters;
  registration::ClusterRefinementStats stats;
  for (auto _ : state) {
    infer::FlowPrediction p = infer::predict_rigid(pair, ransac_ground(), ego);
    stats = infer::refine_prediction(pair, p, ransac_ground(), refine);
    benchmark::DoNotOptimize(p.flow.data());
  }
  set_counters(state, pair);
  state.counters["clusters"] = static_cast<double>(stats.clusters);
  state.counters["refined_points"] = static_cast<double>(stats.points_refined);
}
BENCHMARK(BM_RigidClusters120k)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
