// `sceneflow curves`: learning curves of training runs (a validation value against steps or compute time) as a
// PNG, so that recipes can be compared on one chart.

#include <fmt/core.h>

#include <string>
#include <vector>

#include "commands.hpp"
#include "sceneflow/report/learning_curves.hpp"

namespace sceneflow::cli {

namespace {

struct CurvesArgs {
  std::vector<std::string> runs;
  std::vector<std::string> labels;
  std::string output;
  std::string metric = "epe";
  std::string x = "step";
};

void run_curves(const CurvesArgs& a) {
  if (!a.labels.empty() && a.labels.size() != a.runs.size()) {
    throw CLI::ValidationError("--label", fmt::format("give one label per run ({} runs, {} labels)", a.runs.size(),
                                                      a.labels.size()));
  }
  report::write_learning_curves(a.runs, a.labels, a.metric, a.x, a.output);
  fmt::print("wrote {}\n", a.output);
}

}  // namespace

void add_curves_command(CLI::App& app, const GlobalOptions&) {
  auto* cmd = app.add_subcommand("curves", "Plot the validation curves of training runs against steps or time (PNG)");
  auto a = std::make_shared<CurvesArgs>();
  cmd->add_option("runs", a->runs, "Run folders (from `sceneflow train --out`)")->required()->check(CLI::ExistingDirectory);
  cmd->add_option("--out,-o", a->output, "PNG file to write")->required();
  cmd->add_option("--label", a->labels, "Legend label of each run, in order (repeatable)");
  cmd->add_option("--metric", a->metric, "Validation value: epe, loss, nn, cycle, supervised, acc_strict, ...")
      ->capture_default_str();
  cmd->add_option("--x", a->x, "x axis: step or time (minutes of the run's own compute)")
      ->check(CLI::IsMember({"step", "time"}))
      ->capture_default_str();
  cmd->callback([a] { run_curves(*a); });
}

}  // namespace sceneflow::cli
