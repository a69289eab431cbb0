#pragma once
/// Learning curves of training runs, read from their log.jsonl: a validation value against the training step or
/// the run's own compute time, one line per run, with the zero-prediction level of the same validation points
/// (`zero_epe`) drawn beside it as a line without markers in the run's colour, where the log has it.

#include <string>
#include <vector>

namespace sceneflow::report {

struct CurvePoint {
  double step = 0;
  double seconds = 0;  ///< training wall time up to this step (sum of s_per_step over the train records)
  double value = 0;
  double zero = -1;    ///< the zero prediction's value of the same points (negative: not logged)
};

/// The validation records of a run folder's log.jsonl: `metric` ("epe", "loss", "nn", "cycle", ...) per
/// validation. Throws core::FileError naming the log when it is missing, unreadable or has no such value.
std::vector<CurvePoint> read_learning_curve(const std::string& run_dir, const std::string& metric);

/// Plots the runs' curves (`labels` beside `run_dirs`; empty labels: the folder names) against "step" or
/// "time" (minutes) and writes a PNG. Throws core::ConfigError for another x axis.
void write_learning_curves(const std::vector<std::string>& run_dirs, const std::vector<std::string>& labels,
                           const std::string& metric, const std::string& x_axis, const std::string& path);

}  // namespace sceneflow::report
