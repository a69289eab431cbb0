#include "cli_support.hpp"

#include <ATen/Parallel.h>
#include <fmt/core.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <thread>

#include "sceneflow/nn/allocator.hpp"

namespace sceneflow::cli {

std::filesystem::path executable_folder() {
  std::error_code ec;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec ? std::filesystem::path() : self.parent_path();
}

std::string find_shipped_file(const std::string& relative) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (relative.empty() || fs::path(relative).is_absolute() || fs::exists(relative, ec)) return relative;
  std::vector<fs::path> folders;
  if (const fs::path exe = executable_folder(); !exe.empty()) folders.push_back(exe.parent_path() / "share" / "sceneflow");
#ifdef SCENEFLOW_SOURCE_DIR
  folders.emplace_back(SCENEFLOW_SOURCE_DIR);
#endif
  for (const fs::path& folder : folders) {
    const fs::path candidate = folder / relative;
    if (fs::exists(candidate, ec)) return candidate.string();
  }
  return relative;
}

void configure_threads(const GlobalOptions& options) { nn::configure_threads(options.threads); }

std::string checked_device(const GlobalOptions& options) {
  const std::string& d = options.device;
  if (d == "cpu" || d == "cuda" || (d.rfind("cuda:", 0) == 0 && d.size() > 5 &&
                                    d.find_first_not_of("0123456789", 5) == std::string::npos)) {
    return d;
  }
  throw CLI::ValidationError("--device", "expected cpu, cuda or cuda:N, got '" + d + "'");
}

ProgressDisplay::ProgressDisplay(std::string label, const GlobalOptions& options)
    : label_(std::move(label)),
      enabled_(!options.quiet && (options.progress || isatty(fileno(stderr)) != 0)),
      start_(std::chrono::steady_clock::now()),
      last_draw_(start_ - std::chrono::seconds(1)) {}

ProgressDisplay::~ProgressDisplay() { finish(); }

void ProgressDisplay::update(std::int64_t done, std::int64_t total) {
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  if (done < total && now - last_draw_ < std::chrono::milliseconds(200)) return;
  last_draw_ = now;
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  const double rate = elapsed > 0 ? static_cast<double>(done) / elapsed : 0.0;
  std::string eta = "--:--";
  if (rate > 0 && total >= done) {
    const auto left = static_cast<long>((static_cast<double>(total - done)) / rate);
    eta = fmt::format("{}:{:02d}", left / 60, left % 60);
  }
  const bool is_tty = isatty(fileno(stderr)) != 0;
  fmt::print(stderr, "{}{}  {}/{}  {:.2f}/s  ETA {}{}", is_tty ? "\r\033[K" : "", label_, done, total, rate,
             eta, is_tty ? "" : "\n");
  std::fflush(stderr);
  open_line_ = is_tty;
}

core::ProgressCallback ProgressDisplay::callback() {
  return [this](std::int64_t done, std::int64_t total) { update(done, total); };
}

void ProgressDisplay::finish() {
  if (open_line_) {
    fmt::print(stderr, "\n");
    open_line_ = false;
  }
}

void add_network_domain_options(CLI::App* cmd, double& max_range_m, double& fov_deg) {
  cmd->add_option("--max-range", max_range_m,
                  "Feed the network only points within this horizontal range (m; 0: all), as its training data "
                  "was cropped; the others get the ego flow (with --ego-motion) or the ground's rule")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--fov", fov_deg, "Feed the network only points within this forward field of view (deg; 360: all)")
      ->check(CLI::Range(1.0, 360.0))
      ->capture_default_str();
}

void add_gate_threshold_option(CLI::App* cmd, double& gate_threshold) {
  cmd->add_option("--gate-threshold", gate_threshold,
                  "For a model with a motion gate: points whose gate is below this get no residual flow at all "
                  "(0: the soft gate as trained)")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
}

void add_network_scope_option(CLI::App* cmd, std::string& scope) {
  cmd->add_option("--network-scope", scope,
                  "Where the network runs: everywhere (every point of its domain) or unexplained (only the clusters "
                  "the ego motion does not explain, by --cluster-static-score or --cluster-max-extent, which "
                  "--refine clusters would give the ego motion whatever the network said; the others, and the points "
                  "in no cluster that no patch holds, get the ego flow). unexplained needs --ego-motion, --protocol patches, --refine clusters and "
                  "--cluster-static-score")
      ->check(CLI::IsMember({"everywhere", "unexplained"}))
      ->capture_default_str();
}

void add_passes_option(CLI::App* cmd, int& passes) {
  cmd->add_option("--passes", passes,
                  "Network passes: each after the first moves frame 1 by the flow so far and adds what the network "
                  "predicts from there")
      ->check(CLI::Range(1, 8))
      ->capture_default_str();
}

void add_features_option(CLI::App* cmd, std::string& features) {
  cmd->add_option("--features", features,
                  "Per-point features fed to the network: none (zeros, as for LiDAR) or color (the pair's colours, "
                  "for a model trained with data.features color)")
      ->check(CLI::IsMember({"none", "color"}))
      ->capture_default_str();
}

void check_gate_threshold(double gate_threshold, const nn::FlowNet3D* model, const std::string& path) {
  if (gate_threshold <= 0) return;
  if (model == nullptr) throw CLI::ValidationError("--gate-threshold", "needs a model (--model)");
  if (!(*model)->options().motion_gate()) throw CLI::ValidationError("--gate-threshold", path + " has no motion gate");
}

std::int64_t peak_memory_bytes() {
  std::FILE* f = std::fopen("/proc/self/status", "r");
  if (f == nullptr) return 0;
  char line[256];
  long long kib = 0;
  while (std::fgets(line, sizeof line, f) != nullptr) {
    if (std::sscanf(line, "VmHWM: %lld kB", &kib) == 1) break;
  }
  std::fclose(f);
  return static_cast<std::int64_t>(kib) * 1024;
}

void add_log_options(CLI::App* cmd, std::string& format, std::string& scene) {
  cmd->add_option("--format", format,
                  "Read the input folder as a driving log of this layout: av2, nuscenes, kitti or sweeps (a plain "
                  "folder of sweeps, optional poses.txt and times.txt); default: recognised from its layout")
      ->check(CLI::IsMember({"av2", "nuscenes", "kitti", "sweeps"}));
  cmd->add_option("--scene", scene, "nuScenes: the scene of the dataroot to read (default: every scene)");
}

void add_odometry_options(CLI::App* cmd, std::string& deskew, registration::OdometryOptions& odometry) {
  cmd->add_option("--deskew", deskew,
                  "--ego-motion odometry: deskew each sweep by the motion during it before it is registered (a "
                  "spinning sensor's sweep is not one instant): auto (on for KITTI logs, whose sweeps are raw), on, "
                  "off")
      ->check(CLI::IsMember({"auto", "on", "off"}))
      ->capture_default_str();
  cmd->add_option("--odometry-voxel", odometry.voxel_size, "--ego-motion odometry: voxel of its local map (m)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--odometry-source-voxel", odometry.source_voxel,
                  "--ego-motion odometry: it registers one point per voxel of this many map voxels")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--odometry-max-range", odometry.max_range, "--ego-motion odometry: range of the points it uses (m)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
}

void add_deskew_flow_options(CLI::App* cmd, bool& deskew_flow, double& sweep_rate) {
  cmd->add_flag("--deskew-flow", deskew_flow,
                "Estimate the flow between deskewed frames, for sweeps that are not motion-compensated (raw KITTI, "
                "rolling-shutter simulated sweeps): each method's own ego motion (ICP, poses or odometry) deskews "
                "both frames to their mid-sweep instants, and the flow is reported for the points as recorded; "
                "methods without an ego motion see the sweeps as recorded");
  cmd->add_option("--sweep-rate", sweep_rate,
                  "--deskew-flow: the sensor's sweeps per second, which tells how many sweeps a pair spans (Hz)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
}

std::vector<Eigen::Matrix4d> log_odometry(const NamedLog& l, registration::OdometryOptions o, const std::string& deskew,
                                          std::int64_t sweeps, const GlobalOptions& global) {
  const io::SweepLog& log = l.log;
  const std::int64_t n = sweeps > 0 ? std::min(sweeps, log.size()) : log.size();
  o.deskew = deskew == "on" || (deskew == "auto" && log.format() == io::LogFormat::kKitti);
  registration::Odometry odometry(o);
  ProgressDisplay progress("odometry", global);
  const auto start = std::chrono::steady_clock::now();
  double sigma = 0, matched = 0;
  for (std::int64_t k = 0; k < n; ++k) {
    const registration::OdometryStep step = odometry.register_sweep(log.sweep(k).xyz);
    sigma += step.sigma;
    if (k > 0 && step.source_points > 0) matched += static_cast<double>(step.correspondences) / step.source_points;
    progress.callback()(k + 1, n);
  }
  progress.finish();
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  fmt::print(stderr,
             "odometry{}: {} sweeps in {:.1f} s ({:.0f} ms a sweep, reading included){}; mean threshold {:.3f} m, "
             "{:.0f} % of the source points within the final distance of the map\n",
             l.name.empty() ? "" : " (" + l.name + ")", n, seconds, 1000 * seconds / static_cast<double>(n),
             o.deskew ? ", deskewed" : "", sigma / static_cast<double>(n),
             100 * matched / std::max<double>(1.0, static_cast<double>(n - 1)));
  return odometry.poses();
}

std::optional<std::vector<NamedLog>> open_logs(const std::string& directory, const std::string& format,
                                               const std::string& scene, const io::ReadOptions& read) {
  std::optional<io::LogFormat> kind;
  if (!format.empty()) {
    kind = io::parse_log_format(format, "--format");
  } else {
    kind = io::detect_log_format(directory);
  }
  if (!kind) return std::nullopt;
  std::vector<NamedLog> logs;
  if (*kind == io::LogFormat::kNuscenes && scene.empty()) {
    const std::vector<std::string> scenes = io::nuscenes_scenes(directory);
    for (const std::string& name : scenes) {
      logs.push_back({scenes.size() == 1 ? std::string() : name, io::SweepLog(directory, *kind, read, name)});
    }
  } else {
    logs.push_back({std::string(), io::SweepLog(directory, *kind, read, scene)});
  }
  for (const NamedLog& l : logs) {
    for (const std::string& note : l.log.notes()) {
      fmt::print(stderr, "{}{}: {}\n", directory, l.name.empty() ? "" : " (" + l.name + ")", note);
    }
  }
  return logs;
}

void add_icp_metric_option(CLI::App* cmd, std::string& metric) {
  cmd->add_option("--icp-metric", metric,
                  "What ICP (--baseline icp, --ego-motion icp) minimises: point-to-plane (robust, from the "
                  "point-to-point answer) or point-to-point alone (the classic baseline)")
      ->check(CLI::IsMember({"point-to-plane", "point-to-point"}))
      ->capture_default_str();
}

void add_icp_voxel_option(CLI::App* cmd, double& voxel) {
  cmd->add_option("--icp-voxel", voxel,
                  "ICP of the ego motion (--baseline icp, --ego-motion icp) on one point per voxel of this side "
                  "(m), so that near surfaces, sampled far more densely, weigh no more than far ones (0: every point)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
}

void add_icp_search_option(CLI::App* cmd, double& radius) {
  cmd->add_option("--icp-search", radius,
                  "Where ICP of the ego motion from the identity fits poorly (highway speed: the sensor moved beyond "
                  "ICP's reach), search every horizontal translation up to this far (m) for the one that overlaps "
                  "the sweeps most, start ICP again there, and keep the better fit (0: no search)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
}

void add_ground_options(CLI::App* cmd, std::string& ground, float& height_threshold, const std::string& help) {
  cmd->add_option("--ground", ground,
                  help + ": none, height, ransac, labels, or map (the same as labels: an Argoverse 2 log's ground "
                         "from its map raster, points within 0.3 m of its height)")
      ->check(CLI::IsMember({"none", "height", "ransac", "labels", "map"}))
      ->capture_default_str();
  cmd->add_option("--height-threshold", height_threshold, "Ground height (m, sensor frame) for --ground height")
      ->capture_default_str();
}

void reject_non_finite_numbers(CLI::App& app) {
  const CLI::Validator finite(
      [](std::string& text) -> std::string {
        char* end = nullptr;
        const double value = std::strtod(text.c_str(), &end);
        if (end != text.c_str() && !std::isfinite(value)) return "Value " + text + " is not a finite number";
        return {};
      },
      "", "FINITE");
  for (CLI::Option* option : app.get_options()) {
    if (option->get_type_name().rfind("FLOAT", 0) == 0) option->check(finite);
  }
  for (CLI::App* sub : app.get_subcommands({})) reject_non_finite_numbers(*sub);
}

void add_refinement_options(CLI::App* cmd, infer::RefineOptions& refine) {
  infer::TestTimeOptions& tto = refine.tto;
  cmd->add_option("--tto-steps", tto.steps, "Adam steps of --refine tto on each pair")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--tto-lr", tto.lr, "Learning rate of --refine tto")->check(CLI::PositiveNumber)->capture_default_str();
  cmd->add_option("--tto-batch", tto.batch_size, "Examples of the pair per step of --refine tto")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  registration::FlowMotionOptions& rigid = refine.rigid;
  cmd->add_option("--rigid-surface-distance", rigid.surface_distance,
                  "--refine rigid: a point takes the motion read off the flow where that motion brings it within this "
                  "of frame 1 moved by the flow (m)...")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--rigid-flow-distance", rigid.flow_distance,
                  "--refine rigid: ...and within this of where its own flow takes it (m)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--cluster-search", refine.clusters.search_radius,
                  "--refine clusters: also start each cluster's ICP from the frame-2 clusters of similar size within "
                  "this distance (m; 0: only from the estimate), for objects moving beyond ICP's reach")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--cluster-radius", refine.clusters.cluster_radius,
                  "--refine clusters: linking distance of the Euclidean clustering (m)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--cluster-min-points", refine.clusters.min_cluster_points,
                  "--refine clusters: smallest cluster given its own motion")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--cluster-max-points", refine.clusters.max_registered_points,
                  "--refine clusters: register and score each cluster's motions on at most this many of its points, "
                  "a fixed random subset (0: all), and give the chosen motion to every point; 1000 is about as "
                  "accurate and several times faster on full sweeps")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--cluster-icp-ratio", refine.clusters.icp_ratio,
                  "--refine clusters: ICP's motion replaces the estimate's where its score is at most this fraction")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  cmd->add_option("--cluster-min-motion", refine.clusters.min_estimated_motion,
                  "--refine clusters: a cluster whose estimated flow departs from the ego motion's by less than this "
                  "on average (m) keeps the ego motion unsearched (0: search every cluster; needs --ego-motion)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--cluster-max-extent", refine.clusters.max_extent,
                  "--refine clusters: a cluster wider than this (m, the diagonal of its horizontal bounding box) "
                  "keeps the ego motion unsearched (0: no limit; needs --ego-motion)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--cluster-static-score", refine.clusters.static_score,
                  "--refine clusters: a cluster the ego motion already explains, its mean distance to frame t+1 "
                  "(capped at 0.5 m) at most this (m), keeps the ego motion unsearched (0: search every cluster; "
                  "needs --ego-motion)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--cluster-split-depth", refine.clusters.split_depth,
                  "--refine clusters: a cluster whose motion leaves a tenth of it more than 0.3 m from frame 2 is "
                  "clustered again at half the linking distance, its parts refined on their own and kept where "
                  "they move otherwise (touching objects: a car passing a parked one); at most this many times "
                  "(0: never, the default; 2 helps on real KITTI sweeps and costs static points on simulated ones)")
      ->check(CLI::Range(0, 4))
      ->capture_default_str();
  cmd->add_option("--cluster-nonrigid-extent", refine.clusters.nonrigid_extent,
                  "--refine clusters: a cluster at most this wide (m, the diagonal of its horizontal bounding box) "
                  "that gets a motion of its own also keeps each point's own pull towards frame 2, smoothed over "
                  "its neighbours (non-rigid objects: a walking person's legs and arms; 0: never, the default)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--cluster-nonrigid-distance", refine.clusters.nonrigid_distance,
                  "--cluster-nonrigid-extent: a point pulls towards frame 2's nearest point only within this (m)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--cluster-nonrigid-smoothing", refine.clusters.nonrigid_smoothing,
                  "--cluster-nonrigid-extent: each point's pull is the mean over its cluster's points within this (m)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--cluster-min-constraint", refine.clusters.min_constraint,
                  "--refine clusters: keep a cluster's own motion only where its surfaces constrain its departure "
                  "from the ego motion: mean (n·d)² over its normals n, d that departure's direction, at least this "
                  "(0: no test; needs --ego-motion)")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  cmd->add_option_function<std::string>(
         "--cluster-icp-metric",
         [&refine](const std::string& text) {
           refine.clusters.icp.metric = registration::parse_icp_metric(text, "--cluster-icp-metric");
         },
         "--refine clusters: what each cluster's ICP minimises, point-to-point or point-to-plane")
      ->check(CLI::IsMember({"point-to-point", "point-to-plane"}))
      ->default_str(registration::to_string(refine.clusters.icp.metric));
}

}  // namespace sceneflow::cli
