#pragma once
/// `sceneflow reproduce`: the paper's experiments end to end on the built-in
/// simulated data — data generation, the training stages of every table row,
/// evaluation on the kitti-like test split, and the report.
///
/// OUT/data/{flying,nuscenes-like,kitti-like}   simulated datasets
/// OUT/runs/<experiment>-s<seed>/               one `train` run per stage (resumable)
/// OUT/eval/<model>.json                        metrics of each evaluated model
/// OUT/report.md, OUT/report.json, OUT/*.png    the report
/// OUT/state.json                               finished stages and their wall times
/// Re-running with the same OUT continues where an interrupted run stopped.

#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace sceneflow::report {

struct ReproduceOptions {
  std::string out_dir;
  /// The supervised pre-trained model every row starts from (models/...);
  /// ignored with from_scratch.
  std::string pretrained;
  /// Re-create the pre-trained model with `train` on the flying domain first.
  bool from_scratch = false;
  std::string device = "cpu";
  std::string commit;  ///< recorded in the report's provenance
  int threads = 0;
  /// Folders searched for the viewer's code (viz::find_viewer_assets): with them the report also links
  /// OUT/viewer.html, the rendered test scenes in 3D; empty, or none holding the code, leaves it out (with a log line).
  std::vector<std::string> viewer_folders;
  /// One line per stage event (the CLI prints it).
  std::function<void(const std::string& line)> log;
  /// Training records as they are written (for progress displays).
  std::function<void(const std::string& run, const nlohmann::json& record)> on_record;
};

/// Checks the profile (core::ConfigError naming the key) and runs every stage
/// not yet finished in out_dir. Returns the report's JSON.
nlohmann::json run_reproduction(const nlohmann::json& profile, const ReproduceOptions& options);

}  // namespace sceneflow::report
