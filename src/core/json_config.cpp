#include "sceneflow/core/json_config.hpp"

#include <algorithm>
#include <fstream>
#include <sstream>

#include "sceneflow/core/error.hpp"

namespace sceneflow::core {

nlohmann::json load_json_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw FileError(path, "cannot open file");
  std::stringstream buffer;
  buffer << in.rdbuf();
  return parse_json_config(buffer.str(), path);
}

nlohmann::json parse_json_config(const std::string& text, const std::string& path) {
  nlohmann::json config;
  try {
    config = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    throw FileError(path, "invalid JSON at byte " + std::to_string(e.byte));
  } catch (const nlohmann::json::exception& e) {  // e.g. a number beyond double's range: "1e999"
    throw FileError(path, std::string("invalid JSON: ") + e.what());
  }
  if (!config.is_object()) throw FileError(path, "expected a JSON object at the top level");
  return config;
}

void apply_override(nlohmann::json& config, const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw ConfigError(assignment, "an override must look like key=value (e.g. train.lr=1e-4)");
  }
  try {
    // Config files are UTF-8 (the parser checks); a command-line string need not be, and every later dump
    // of the config (the checkpoint, messages) would throw on it.
    (void)nlohmann::json(assignment).dump();
  } catch (const nlohmann::json::type_error&) {
    throw ConfigError(assignment.substr(0, eq), "the override is not valid UTF-8 text");
  }
  const std::string key = assignment.substr(0, eq);
  const std::string text = assignment.substr(eq + 1);
  nlohmann::json value = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (value.is_discarded()) value = text;

  nlohmann::json* node = &config;
  std::size_t begin = 0;
  while (true) {
    const auto dot = key.find('.', begin);
    const std::string part = key.substr(begin, dot == std::string::npos ? std::string::npos : dot - begin);
    if (part.empty()) throw ConfigError(key, "empty component in override key");
    if (node->is_array()) {  // "data.train.0.path": an index into an existing array
      // At most 9 digits: a longer index is out of any array here, and std::stoul would throw on it.
      if (part.find_first_not_of("0123456789") != std::string::npos || part.size() > 9 ||
          std::stoul(part) >= node->size()) {
        throw ConfigError(key,
                          "'" + part + "' is not an index of the array (size " + std::to_string(node->size()) + ")");
      }
      const std::size_t index = std::stoul(part);
      if (dot == std::string::npos) {
        (*node)[index] = value;
        return;
      }
      node = &(*node)[index];
      begin = dot + 1;
      continue;
    }
    if (!node->is_object()) {
      if (!node->is_null()) throw ConfigError(key, "'" + part + "' is inside a value that is not an object");
      *node = nlohmann::json::object();
    }
    if (dot == std::string::npos) {
      (*node)[part] = value;
      return;
    }
    node = &(*node)[part];
    begin = dot + 1;
  }
}

void apply_overrides(nlohmann::json& config, const std::vector<std::string>& assignments) {
  for (const auto& a : assignments) apply_override(config, a);
}

void reject_unknown_keys(const nlohmann::json& config, const std::vector<std::string>& known,
                         const std::string& prefix) {
  if (!config.is_object()) throw ConfigError(prefix, "expected an object");
  for (const auto& item : config.items()) {
    if (std::find(known.begin(), known.end(), item.key()) == known.end()) {
      throw ConfigError(prefix.empty() ? item.key() : prefix + "." + item.key(), "unknown key");
    }
  }
}

}  // namespace sceneflow::core
