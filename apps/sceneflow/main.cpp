// sceneflow: self-supervised scene flow for LiDAR point clouds.
// Exit codes: 0 success, 2 usage error, 1 runtime error.

#include <CLI/CLI.hpp>
#include <c10/util/Exception.h>
#include <fmt/core.h>

#include <cstdio>
#include <exception>
#include <string>

#include "cli_support.hpp"
#include "commands.hpp"
#include "sceneflow/core/error.hpp"
#include "sceneflow/core/version.hpp"

namespace {

std::string first_line(const std::string& text) { return text.substr(0, text.find('\n')); }

int report(const std::string& message, int code) {
  fmt::print(stderr, "sceneflow: error: {}\n", first_line(message));
  return code;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace sceneflow;
  CLI::App app{"sceneflow: self-supervised scene flow estimation on LiDAR point clouds", "sceneflow"};
  app.set_version_flag("--version", "sceneflow " + core::version());
  app.require_subcommand(1);
  app.fallthrough();

  cli::GlobalOptions global;
  app.add_option("--threads", global.threads, "Compute threads (default: all hardware threads)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--device", global.device, "Compute device: cpu, cuda or cuda:N");
  app.add_flag("--progress", global.progress, "Show progress even when stderr is not a terminal");
  app.add_flag("--quiet,-q", global.quiet, "Never show progress");
  app.parse_complete_callback([&global] { cli::configure_threads(global); });

  cli::add_info_command(app, global);
  cli::add_convert_command(app, global);
  cli::add_infer_command(app, global);
  cli::add_render_command(app, global);
  cli::add_view_command(app, global);
  cli::add_reproduce_command(app, global);
  cli::add_simulate_command(app, global);
  cli::add_train_command(app, global);
  cli::add_eval_command(app, global);
  cli::add_curves_command(app, global);
  cli::reject_non_finite_numbers(app);

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    fmt::print(stderr, "sceneflow: usage error: {}\nRun 'sceneflow --help' for usage.\n", first_line(e.what()));
    return 2;
  } catch (const core::Error& e) {
    return report(e.what(), 1);
  } catch (const c10::Error& e) {
    return report(e.what_without_backtrace(), 1);
  } catch (const std::exception& e) {
    return report(e.what(), 1);
  }
  return 0;
}
