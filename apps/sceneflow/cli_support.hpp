#pragma once
// What every command shares: global options, thread setup, progress display.

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "sceneflow/core/progress.hpp"
#include "sceneflow/registration/odometry.hpp"
#include "sceneflow/infer/refine.hpp"
#include "sceneflow/io/sweep_log.hpp"

namespace sceneflow::cli {

/// Options given before or after the command name.
struct GlobalOptions {
  int threads = 0;             ///< 0: all hardware threads
  std::string device = "cpu";  ///< "cpu" or "cuda[:N]"
  bool progress = false;       ///< show progress even when stderr is not a terminal
  bool quiet = false;          ///< never show progress
};

/// Applies --threads to LibTorch (intra-op) and pins BLAS to one thread so
/// that its own pool does not compete with LibTorch's.
void configure_threads(const GlobalOptions& options);

/// Adds to every floating-point option of `app` and its subcommands (all levels) a check that rejects NaN and
/// infinities, which the range checks let through; call it once every option is added.
void reject_non_finite_numbers(CLI::App& app);

/// The folder of the running executable (from /proc/self/exe); empty where that cannot be read.
std::filesystem::path executable_folder();

/// Where the files that ship with sceneflow (configs/, models/) are looked for, in order: the working directory,
/// <prefix>/share/sceneflow next to the executable (an installed sceneflow), the source tree it was built from.
/// A path that is absolute or exists as given is returned as it is; otherwise the first folder that holds
/// `relative` gives it; where none does, `relative` is returned unchanged (so that the error names it).
std::string find_shipped_file(const std::string& relative);

/// Checks --device and returns it in canonical form; throws CLI::ValidationError.
std::string checked_device(const GlobalOptions& options);

/// --max-range and --fov: the network's input domain (infer::InferenceOptions::max_range_m / fov_deg), shared by
/// the commands that run a model.
void add_network_domain_options(CLI::App* cmd, double& max_range_m, double& fov_deg);

/// --gate-threshold: a hard decision of a gated model's motion gate (infer::InferenceOptions::gate_threshold);
/// shared by infer and eval.
void add_gate_threshold_option(CLI::App* cmd, double& gate_threshold);
void add_network_scope_option(CLI::App* cmd, std::string& scope);

/// --passes: how many network passes inference makes (InferenceOptions::passes).
void add_passes_option(CLI::App* cmd, int& passes);

/// --features none|color: the network's per-point features (InferenceOptions::features).
void add_features_option(CLI::App* cmd, std::string& features);

/// Throws CLI::ValidationError naming --gate-threshold when a threshold is set and `model` (read from `path`;
/// null: none given) has no motion gate.
void check_gate_threshold(double gate_threshold, const nn::FlowNet3D* model, const std::string& path);

/// The settings of the refinements: --tto-steps, --tto-lr, --tto-batch (`--refine tto`, infer/test_time.hpp) and
/// --cluster-search (`--refine clusters`, registration/clusters.hpp). `refine.method` is left alone.
void add_refinement_options(CLI::App* cmd, infer::RefineOptions& refine);

/// --ground none|height|ransac|labels (`help` says what is done with the ground) and --height-threshold, as
/// infer, convert, render and view take them (eval adds `auto`).
void add_ground_options(CLI::App* cmd, std::string& ground, float& height_threshold, const std::string& help);

/// --icp-metric point-to-plane|point-to-point: what ICP (the baseline and --ego-motion icp) minimises.
void add_icp_metric_option(CLI::App* cmd, std::string& metric);
/// --icp-voxel: IcpOptions::voxel_size of the ego motion's ICP.
void add_icp_voxel_option(CLI::App* cmd, double& voxel);
/// --icp-search: the translation search of a poorly fitting ICP ego motion (registration/translation_search.hpp).
void add_icp_search_option(CLI::App* cmd, double& radius);

/// One log of a log folder, with the name its outputs go under ("" for a single log).
struct NamedLog {
  std::string name;
  io::SweepLog log;
};

/// --format and --scene: how a folder is read as a driving log (io/sweep_log.hpp).
void add_log_options(CLI::App* cmd, std::string& format, std::string& scene);

/// The logs of `directory`: one, or one per scene of a nuScenes dataroot (`scene` picks one). The format is
/// `format` when given ("av2", ...; "" = recognise the layout); nullopt when no format is given and the folder is
/// not laid out as a log. Prints the logs' notes to stderr.
std::optional<std::vector<NamedLog>> open_logs(const std::string& directory, const std::string& format,
                                               const std::string& scene, const io::ReadOptions& read);

/// --deskew, --odometry-voxel and --odometry-max-range: the sequence odometry of --ego-motion odometry.
void add_odometry_options(CLI::App* cmd, std::string& deskew, registration::OdometryOptions& odometry);

/// --deskew-flow and --sweep-rate: the flow pipeline on deskewed frames (infer/deskew.hpp).
void add_deskew_flow_options(CLI::App* cmd, bool& deskew_flow, double& sweep_rate);

/// The odometry's world-from-sensor pose of each of the first `sweeps` sweeps of `log` (all when 0), deskewing
/// them when `deskew` is "on", or "auto" and the log is KITTI (raw sweeps). Prints its time and fit to stderr.
std::vector<Eigen::Matrix4d> log_odometry(const NamedLog& log, registration::OdometryOptions options,
                                          const std::string& deskew, std::int64_t sweeps, const GlobalOptions& global);

/// The process's peak resident memory in bytes (VmHWM), 0 where the system does not say.
std::int64_t peak_memory_bytes();

/// A one-line progress display on stderr: "label  37/120  4.1/s  ETA 0:20".
/// Shown only on a terminal (or with --progress), never with --quiet.
class ProgressDisplay {
 public:
  ProgressDisplay(std::string label, const GlobalOptions& options);
  ~ProgressDisplay();
  ProgressDisplay(const ProgressDisplay&) = delete;
  ProgressDisplay& operator=(const ProgressDisplay&) = delete;

  void update(std::int64_t done, std::int64_t total);
  /// A callback for library functions that report progress.
  core::ProgressCallback callback();
  /// Ends the line (called by the destructor too).
  void finish();

 private:
  std::string label_;
  bool enabled_;
  bool open_line_ = false;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_draw_;
};

}  // namespace sceneflow::cli
