#include "sceneflow/core/error.hpp"

#include <utility>

namespace sceneflow::core {

FileError::FileError(std::string path, std::string reason)
    : Error(path + ": " + reason), path_(std::move(path)), reason_(std::move(reason)) {}

ConfigError::ConfigError(std::string key, std::string reason)
    : Error(key + ": " + reason), key_(std::move(key)), reason_(std::move(reason)) {}

}  // namespace sceneflow::core
