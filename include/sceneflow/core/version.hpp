#pragma once
#include <string>

namespace sceneflow::core {

/// The library's version, "MAJOR.MINOR.PATCH".
std::string version();

}  // namespace sceneflow::core
