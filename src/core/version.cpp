#include "sceneflow/core/version.hpp"

namespace sceneflow::core {

std::string version() { return SCENEFLOW_VERSION; }

}  // namespace sceneflow::core
