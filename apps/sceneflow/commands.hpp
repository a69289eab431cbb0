#pragma once
// Each command lives in its own file and registers itself on the app.

#include <CLI/CLI.hpp>

#include "cli_support.hpp"

namespace sceneflow::cli {

// Keep in the order `sceneflow --help` lists them.
// (commands are added here as they land)

}  // namespace sceneflow::cli
