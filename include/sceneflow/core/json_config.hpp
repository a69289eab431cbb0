#pragma once
/// JSON configuration files with command-line overrides ("train.lr=3e-4").

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace sceneflow::core {

/// Reads a JSON object from `path`; throws FileError naming the path and the
/// parse error's position.
nlohmann::json load_json_file(const std::string& path);

/// The same for the text of a file named `path` (FileError naming it for invalid JSON, a number beyond the
/// range of a double, or a top level that is not an object).
nlohmann::json parse_json_config(const std::string& text, const std::string& path);

/// Applies "dotted.key=value" to `config`. The value is parsed as JSON when it
/// is valid JSON (numbers, true/false, null, arrays, quoted strings) and taken
/// as a plain string otherwise. Intermediate objects are created as needed.
/// Throws ConfigError naming the override when it has no '=' or an empty key.
void apply_override(nlohmann::json& config, const std::string& assignment);

/// Applies each override in order.
void apply_overrides(nlohmann::json& config, const std::vector<std::string>& assignments);

/// Throws ConfigError for the first key of `config` (an object) that is not in
/// `known`, naming it as "<prefix>.<key>"; catches typos in config files.
void reject_unknown_keys(const nlohmann::json& config, const std::vector<std::string>& known,
                         const std::string& prefix);

}  // namespace sceneflow::core
