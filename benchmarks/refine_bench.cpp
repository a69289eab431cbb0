// The label-free pipeline of `sceneflow infer` without a network on a 120k-point 360° pair: RANSAC ground
// removal, ICP ego motion, then the rigid-cluster refinement (--refine clusters), whole and stage by stage, on one
// thread and two, at the default and the fast settings. The pair is a kitti-like scene cast by a 64-beam sensor at
// 1875 azimuth steps (120,000 rays) with the whole circle kept; one more is a real KITTI raw pair. Beside them: the
// label-free stream over the two real KITTI drives, and a network pipeline on the real 360° Argoverse 2 sweeps, each
// as before and as now in the same run.
//
//   build/benchmarks/refine_bench --benchmark_counters_tabular=true

#include <ATen/Parallel.h>
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <random>

#include "sceneflow/data/transforms.hpp"
#include "sceneflow/infer/pipeline.hpp"
#include "sceneflow/infer/refine.hpp"
#include "sceneflow/infer/stream.hpp"
#include "sceneflow/io/cloud_file.hpp"
#include "sceneflow/io/poses.hpp"
#include "sceneflow/nn/allocator.hpp"
#include "sceneflow/nn/model_file.hpp"
#include "sceneflow/registration/clusters.hpp"
#include "sceneflow/sim/dataset.hpp"

namespace {

using namespace sceneflow;

// The allocator as the tool configures it at its start, before any model is made.
const bool allocator_configured = nn::configure_allocator();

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

// The whole label-free pipeline (`infer --ground ransac --ego-motion icp --refine clusters`): ground, ICP ego
// motion, clusters with frame-2 hypotheses. arg 0: threads; arg 1: the settings, 0 the defaults (every point
// registered, as before) and 1 the fast ones (--icp-voxel 0.3 --cluster-max-points 1000), whose accuracy
// docs/results.md compares with the defaults'.
void run_label_free_pipeline(benchmark::State& state, const core::FramePair& pair) {
  at::set_num_threads(static_cast<int>(state.range(0)));
  const bool fast = state.range(1) == 1;
  registration::EgoMotionOptions ego;
  ego.source = registration::EgoMotion::kIcp;
  ego.icp.voxel_size = fast ? 0.3 : 0.0;
  infer::RefineOptions refine;
  refine.method = infer::Refinement::kClusters;
  refine.clusters.max_registered_points = fast ? 1000 : 0;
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

void BM_RigidClusters120k(benchmark::State& state) { run_label_free_pipeline(state, sweep_pair()); }
BENCHMARK(BM_RigidClusters120k)->ArgsProduct({{1, 2}, {0, 1}})->Unit(benchmark::kMillisecond)->UseRealTime();

// The same on two consecutive real sweeps of the KITTI raw drive 0005 (sweeps 60 and 61, 123k points each, not
// motion-compensated), where ../shared/realdata is at hand; skipped otherwise.
void BM_RigidClustersKittiRaw(benchmark::State& state) {
  static const std::optional<core::FramePair> pair = []() -> std::optional<core::FramePair> {
    const std::filesystem::path dir = std::filesystem::path(SCENEFLOW_REALDATA_DIR) / "kitti-raw-2011_09_26_drive_0005";
    if (!std::filesystem::exists(dir / "0000000060.bin.zst")) return std::nullopt;
    core::FramePair p;
    p.pos1 = io::read_cloud((dir / "0000000060.bin.zst").string()).xyz;
    p.pos2 = io::read_cloud((dir / "0000000061.bin.zst").string()).xyz;
    return p;
  }();
  if (!pair) {
    state.SkipWithError("no real sweeps: ../shared/realdata/kitti-raw-2011_09_26_drive_0005 is absent");
    return;
  }
  run_label_free_pipeline(state, *pair);
}
BENCHMARK(BM_RigidClustersKittiRaw)->ArgsProduct({{1, 2}, {0, 1}})->Unit(benchmark::kMillisecond)->UseRealTime();

// The streamed label-free pipeline over a whole real KITTI raw drive (arg 2: 0 drive 0005, 154 sweeps; 1 the
// 22-sweep drive), read into memory first: RANSAC ground, odometry with deskewing, clusters at the fast settings and
// --cluster-static-score 0.08, as `infer DRIVE --format sweeps --deskew on --ego-motion odometry` runs it. One
// iteration is one pass over the drive; the counters give the median and 90th percentile of the time from a
// sweep's push to its pair's flow. arg 0: threads; arg 1: 0 one stage after another and each pair clustering both
// of its frames (the implementation before StreamOptions::concurrent), 1 concurrent (the default). The same flows
// either way (LabelFreeStreamModes tests).
std::vector<core::Points> read_drive(const char* name) {
  std::vector<core::Points> out;
  const std::filesystem::path dir = std::filesystem::path(SCENEFLOW_REALDATA_DIR) / name;
  for (int k = 0;; ++k) {
    char file[32];
    std::snprintf(file, sizeof file, "%010d.bin.zst", k);
    if (!std::filesystem::exists(dir / file)) break;
    out.push_back(io::read_cloud((dir / file).string()).xyz);
  }
  return out;
}

const std::vector<core::Points>& drive_sweeps(int drive) {
  static const std::vector<core::Points> d0005 = read_drive("kitti-raw-2011_09_26_drive_0005");
  static const std::vector<core::Points> d22 = read_drive("kitti-raw-22-sweeps");
  return drive == 0 ? d0005 : d22;
}

void BM_StreamKittiRaw(benchmark::State& state) {
  const std::vector<core::Points>& sweeps = drive_sweeps(static_cast<int>(state.range(2)));
  if (sweeps.size() < 2) {
    state.SkipWithError("no real sweeps: the KITTI raw drives of ../shared/realdata are absent");
    return;
  }
  at::set_num_threads(static_cast<int>(state.range(0)));
  infer::StreamOptions o;
  o.ground = ransac_ground();
  o.odometry.deskew = true;
  o.refine.method = infer::Refinement::kClusters;
  o.refine.clusters.max_registered_points = 1000;
  o.refine.clusters.static_score = 0.08;
  o.concurrent = state.range(1) == 1;
  std::vector<double> latency;
  for (auto _ : state) {
    infer::LabelFreeStream stream(o);
    for (const core::Points& sweep : sweeps) {
      const auto start = std::chrono::steady_clock::now();
      const std::optional<infer::StreamPair> out = stream.push(sweep);
      if (out) {
        latency.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
        benchmark::DoNotOptimize(out->prediction.flow.data());
      }
    }
  }
  std::sort(latency.begin(), latency.end());
  state.counters["median_ms"] = latency[latency.size() / 2];
  state.counters["p90_ms"] = latency[latency.size() * 9 / 10];
  state.counters["pairs/s"] = benchmark::Counter(static_cast<double>(latency.size()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_StreamKittiRaw)
    ->ArgsProduct({{1, 2}, {0, 1}, {0, 1}})
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The stream's stages one by one on real sweeps of drive 0005: the odometry's map built from sweeps 0–59, then
// sweep 60 and the pair 59 → 60. arg 0, the stage: 0 ground (RANSAC, one sweep); 1 the odometry's registration of
// the sweep onto the map (Odometry::locate, deskewed, the map's kd-tree built beforehand); 2 that kd-tree
// (Odometry::index_map's work); 3 clustering one sweep's non-ground points (registration::cluster_frame); 4 the
// clusters step of the pair given both sweeps' clusters and frame 2's kd-tree, as the stream runs it. arg 1: threads.
struct StreamStageInputs {
  std::optional<registration::Odometry> odometry;
  core::Points sweep;
  core::Points pos1, pos2;  // non-ground points of sweeps 59 and 60
  registration::RigidMotion ego;
  registration::FrameClusters clusters1, clusters2;
  std::optional<registration::PointIndex> index2;
  registration::ClusterRefinementOptions clusters;
};

StreamStageInputs* stream_stage_inputs() {
  static const std::unique_ptr<StreamStageInputs> in = []() -> std::unique_ptr<StreamStageInputs> {
    const std::vector<core::Points>& sweeps = drive_sweeps(0);
    if (sweeps.size() < 61) return nullptr;
    auto s = std::make_unique<StreamStageInputs>();
    registration::OdometryOptions o;
    o.deskew = true;
    s->odometry.emplace(o);
    for (int k = 0; k < 60; ++k) s->odometry->register_sweep(sweeps[static_cast<std::size_t>(k)]);
    s->sweep = sweeps[60];
    const Eigen::Matrix4d before = s->odometry->poses().back();
    const Eigen::Matrix4d after = s->odometry->locate(s->sweep).step.pose;
    s->ego = registration::RigidMotion::from_matrix(io::relative_motion(before, after));
    s->pos1 = core::select_rows(sweeps[59], data::non_ground(sweeps[59], ransac_ground()));
    s->pos2 = core::select_rows(s->sweep, data::non_ground(s->sweep, ransac_ground()));
    s->clusters.max_registered_points = 1000;
    s->clusters.static_score = 0.08;
    s->clusters1 = registration::cluster_frame(s->pos1, s->clusters);
    s->clusters2 = registration::cluster_frame(s->pos2, s->clusters);
    s->index2.emplace(s->pos2);
    return s;
  }();
  return in.get();
}

void BM_StreamStageKittiRaw(benchmark::State& state) {
  StreamStageInputs* in = stream_stage_inputs();  // locate() builds the map's kd-tree once, then reuses it
  if (in == nullptr) {
    state.SkipWithError("no real sweeps: ../shared/realdata/kitti-raw-2011_09_26_drive_0005 is absent");
    return;
  }
  at::set_num_threads(static_cast<int>(state.range(1)));
  const core::Points ego_flow = registration::ego_flow(in->pos1, in->ego);
  registration::ClusterFrames frames;
  frames.clusters1 = &in->clusters1;
  frames.clusters2 = &in->clusters2;
  frames.index2 = &*in->index2;
  for (auto _ : state) {
    switch (state.range(0)) {
      case 0: benchmark::DoNotOptimize(data::non_ground(in->sweep, ransac_ground()).data()); break;
      case 1: benchmark::DoNotOptimize(in->odometry->locate(in->sweep).step.pose.data()); break;
      case 2: benchmark::DoNotOptimize(registration::PointIndex(in->odometry->map_points()).size()); break;
      case 3: benchmark::DoNotOptimize(registration::cluster_frame(in->pos2, in->clusters).labels.data()); break;
      default:
        benchmark::DoNotOptimize(registration::refine_flow_by_clusters(in->pos1, ego_flow, in->pos2, in->clusters,
                                                                       nullptr, &in->ego, nullptr, &frames)
                                     .data());
    }
  }
  state.counters["points"] = static_cast<double>(in->sweep.rows());
}
BENCHMARK(BM_StreamStageKittiRaw)->ArgsProduct({{0, 1, 2, 3, 4}, {1, 2}})->Unit(benchmark::kMillisecond)->UseRealTime();

// A network pipeline on a full 360° sweep: the two consecutive real Argoverse 2 sweeps of ../shared/realdata/av2-sweeps
// (88k points each), p8 (models/flownet3d-kitti-residual-label-free.pt) on 1024-point patches under voxel ICP, its
// gate at 0.5, then the clusters at --cluster-max-points 1000 --cluster-static-score 0.08, as infer::Pipeline runs
// it. arg 0: threads; arg 1: the network everywhere (0, before) or only where the ego motion leaves a cluster
// unexplained (1, --network-scope unexplained).
void BM_NetworkPipelineAv2Sweeps(benchmark::State& state) {
  const std::filesystem::path dir = std::filesystem::path(SCENEFLOW_REALDATA_DIR) / "av2-sweeps";
  if (!std::filesystem::exists(dir / "sweep1.npy")) {
    state.SkipWithError("no real sweeps: ../shared/realdata/av2-sweeps is absent");
    return;
  }
  static const core::FramePair pair = [&] {
    core::FramePair p;
    p.pos1 = io::read_cloud((dir / "sweep0.npy").string()).xyz;
    p.pos2 = io::read_cloud((dir / "sweep1.npy").string()).xyz;
    return p;
  }();
  static nn::FlowNet3D model = nn::load_model(std::string(SCENEFLOW_MODELS_DIR) + "/flownet3d-kitti-residual-label-free.pt");
  nn::configure_threads(static_cast<int>(state.range(0)));  // as the tool sets them
  infer::PipelineOptions o;
  o.inference.protocol = infer::Protocol::kPatches;
  o.inference.num_points = 1024;
  o.inference.gate_threshold = 0.5;
  o.inference.ground = ransac_ground();
  o.inference.ego.source = registration::EgoMotion::kIcp;
  o.inference.ego.icp.voxel_size = 0.3;
  o.refine.method = infer::Refinement::kClusters;
  o.refine.clusters.max_registered_points = 1000;
  o.refine.clusters.static_score = 0.08;
  o.network_scope = state.range(1) == 1 ? infer::NetworkScope::kUnexplained : infer::NetworkScope::kEverywhere;
  const infer::Pipeline pipeline(o, &model);
  benchmark::DoNotOptimize(pipeline.run(pair).flow.data());  // the first forward passes set up their kernels
  std::int64_t from_network = 0;
  for (auto _ : state) {
    const infer::FlowPrediction p = pipeline.run(pair);
    from_network = std::count(p.from_network.begin(), p.from_network.end(), std::uint8_t{1});
    benchmark::DoNotOptimize(p.flow.data());
  }
  set_counters(state, pair);
  state.counters["network_points"] = static_cast<double>(from_network);
}
BENCHMARK(BM_NetworkPipelineAv2Sweeps)->ArgsProduct({{1, 2}, {0, 1}})->Unit(benchmark::kMillisecond)->UseRealTime();

// The pipeline's stages one by one on the same pair, each from the previous stage's output computed once outside
// the timed loop: where a pair's time goes.
struct StageInputs {
  core::Points pos1, pos2;  // non-ground points of both frames
  registration::RigidMotion ego;
  core::Points ego_flow;
};

const StageInputs& stage_inputs() {
  static const StageInputs inputs = [] {
    const core::FramePair& pair = sweep_pair();
    StageInputs in;
    in.pos1 = core::select_rows(pair.pos1, data::non_ground(pair.pos1, ransac_ground()));
    in.pos2 = core::select_rows(pair.pos2, data::non_ground(pair.pos2, ransac_ground()));
    registration::EgoMotionOptions ego;
    ego.source = registration::EgoMotion::kIcp;
    in.ego = registration::estimate_ego_motion(pair, in.pos1, in.pos2, ego);
    in.ego_flow = registration::ego_flow(in.pos1, in.ego);
    return in;
  }();
  return inputs;
}

// RANSAC ground removal of both frames.
void BM_StageGround120k(benchmark::State& state) {
  const core::FramePair& pair = sweep_pair();
  for (auto _ : state) {
    benchmark::DoNotOptimize(data::non_ground(pair.pos1, ransac_ground()).data());
    benchmark::DoNotOptimize(data::non_ground(pair.pos2, ransac_ground()).data());
  }
  set_counters(state, pair);
}
BENCHMARK(BM_StageGround120k)->Unit(benchmark::kMillisecond)->UseRealTime();

// ICP ego motion of the non-ground points with its fit (arg 0: voxel of the registered points in mm, 0: every
// point; arg 1: threads).
void BM_StageEgoMotion120k(benchmark::State& state) {
  at::set_num_threads(static_cast<int>(state.range(1)));
  const StageInputs& in = stage_inputs();
  registration::EgoMotionOptions ego;
  ego.source = registration::EgoMotion::kIcp;
  ego.icp.voxel_size = static_cast<double>(state.range(0)) / 1000.0;
  for (auto _ : state) {
    const registration::EgoMotionEstimate e = registration::estimate_ego_motion_fit(core::FramePair(), in.pos1, in.pos2, ego);
    benchmark::DoNotOptimize(e.motion.translation.data());
  }
  state.counters["points1"] = static_cast<double>(in.pos1.rows());
}
BENCHMARK(BM_StageEgoMotion120k)->ArgsProduct({{0, 300}, {1, 2}})->Unit(benchmark::kMillisecond)->UseRealTime();

// The cluster refinement of the ego flow (arg 0: threads; arg 1: max_registered_points, 0: every point).
void BM_StageClusters120k(benchmark::State& state) {
  at::set_num_threads(static_cast<int>(state.range(0)));
  const StageInputs& in = stage_inputs();
  registration::ClusterRefinementOptions options;
  options.max_registered_points = state.range(1);
  registration::ClusterRefinementStats stats;
  for (auto _ : state) {
    const core::Points refined =
        registration::refine_flow_by_clusters(in.pos1, in.ego_flow, in.pos2, options, &stats, &in.ego);
    benchmark::DoNotOptimize(refined.data());
  }
  state.counters["clusters"] = static_cast<double>(stats.clusters);
}
BENCHMARK(BM_StageClusters120k)->ArgsProduct({{1, 2}, {0, 1000, 2000}})->Unit(benchmark::kMillisecond)->UseRealTime();

// The clustering alone (registration::euclidean_clusters, the default 1.25 m radius) on the non-ground frame-1
// points of the same pair, and on a denser cloud: `arg` points on two 120 m walls and 841 boxes within 60 m
// (what scripts/limits.sh feeds `infer`, at 2M points), where a radius search per point meets thousands of
// neighbours.
// Times euclidean_clusters at the refinement's defaults (1.25 m, clusters of 10 points or more) on `points`.
void run_clustering(benchmark::State& state, const core::Points& points) {
  std::int32_t clusters = 0;
  for (auto _ : state) {
    const std::vector<std::int32_t> labels = registration::euclidean_clusters(points, 1.25, 10);
    clusters = *std::max_element(labels.begin(), labels.end()) + 1;
  }
  state.counters["points"] = static_cast<double>(points.rows());
  state.counters["clusters"] = clusters;
}

void BM_EuclideanClusters120k(benchmark::State& state) {
  const core::FramePair& pair = sweep_pair();
  const data::Indices keep = data::non_ground(pair.pos1, ransac_ground());
  const core::Points points = core::select_rows(pair.pos1, keep);
  run_clustering(state, points);
}
BENCHMARK(BM_EuclideanClusters120k)->Unit(benchmark::kMillisecond)->UseRealTime();

core::Points walls_and_boxes(std::int64_t n) {
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  core::Points p(n, 3);
  for (std::int64_t i = 0; i < n; ++i) {
    if (i % 2 == 0) {
      p.row(i) << (i % 4 == 0 ? -20.f : 25.f), -60.f + 120.f * u(rng), -1.7f + 4.7f * u(rng);
    } else {
      const float cx = 4.f * static_cast<float>(i % 29) - 56.f, cy = 4.f * static_cast<float>((i / 29) % 29) - 56.f;
      p.row(i) << cx + 2.f * u(rng), cy + 1.5f * u(rng), -1.7f + 1.7f * u(rng);
    }
  }
  return p;
}

void BM_EuclideanClustersDense(benchmark::State& state) {
  const core::Points points = walls_and_boxes(state.range(0));
  run_clustering(state, points);
}
BENCHMARK(BM_EuclideanClustersDense)->Arg(100'000)->Arg(400'000)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
