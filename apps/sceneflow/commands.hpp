#pragma once
// Each command lives in its own file and registers itself on the app.

#include <CLI/CLI.hpp>

#include "cli_support.hpp"

namespace sceneflow::cli {

// Keep in the order `sceneflow --help` lists them.
void add_info_command(CLI::App& app, const GlobalOptions& global);
void add_convert_command(CLI::App& app, const GlobalOptions& global);
void add_infer_command(CLI::App& app, const GlobalOptions& global);
void add_render_command(CLI::App& app, const GlobalOptions& global);
void add_view_command(CLI::App& app, const GlobalOptions& global);
void add_reproduce_command(CLI::App& app, const GlobalOptions& global);
void add_simulate_command(CLI::App& app, const GlobalOptions& global);
void add_train_command(CLI::App& app, const GlobalOptions& global);
void add_eval_command(CLI::App& app, const GlobalOptions& global);
void add_curves_command(CLI::App& app, const GlobalOptions& global);

}  // namespace sceneflow::cli
