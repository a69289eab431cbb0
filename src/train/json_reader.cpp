#include "json_reader.hpp"

#include <fmt/core.h>

#include <cmath>

#include "sceneflow/core/error.hpp"

namespace sceneflow::train::detail {

JsonReader::JsonReader(const nlohmann::json& json, std::string prefix) : json_(json), prefix_(std::move(prefix)) {
  if (!json_.is_object()) throw core::ConfigError(prefix_.empty() ? "config" : prefix_, "expected an object");
}

std::string JsonReader::name(const char* key) const { return prefix_.empty() ? key : prefix_ + "." + key; }

const nlohmann::json* JsonReader::find(const char* key) {
  known_.insert(key);
  const auto it = json_.find(key);
  return it == json_.end() ? nullptr : &*it;
}

const nlohmann::json* JsonReader::get(const char* key) { return find(key); }

void JsonReader::read(const char* key, double& value) {
  const nlohmann::json* v = find(key);
  if (!v) return;
  if (!v->is_number()) throw core::ConfigError(name(key), "expected a number, got " + v->dump());
  value = v->get<double>();
  if (!std::isfinite(value)) throw core::ConfigError(name(key), "must be finite");
}

void JsonReader::read(const char* key, std::int64_t& value) {
  const nlohmann::json* v = find(key);
  if (!v) return;
  if (!v->is_number_integer()) throw core::ConfigError(name(key), "expected an integer, got " + v->dump());
  value = v->get<std::int64_t>();
}

void JsonReader::read(const char* key, std::uint64_t& value) {
  const nlohmann::json* v = find(key);
  if (!v) return;
  if (!v->is_number_integer() || (!v->is_number_unsigned() && v->get<std::int64_t>() < 0)) {
    throw core::ConfigError(name(key), "expected a non-negative integer, got " + v->dump());
  }
  value = v->get<std::uint64_t>();
}

void JsonReader::read(const char* key, bool& value) {
  const nlohmann::json* v = find(key);
  if (!v) return;
  if (!v->is_boolean()) throw core::ConfigError(name(key), "expected true or false, got " + v->dump());
  value = v->get<bool>();
}

void JsonReader::read(const char* key, std::string& value) {
  const nlohmann::json* v = find(key);
  if (!v) return;
  if (!v->is_string()) throw core::ConfigError(name(key), "expected a string, got " + v->dump());
  value = v->get<std::string>();
}

void JsonReader::finish() const {
  for (const auto& item : json_.items()) {
    if (known_.count(item.key()) == 0) throw core::ConfigError(name(item.key().c_str()), "unknown key");
  }
}

void require_positive(const std::string& key, double value) {
  if (!(value > 0) || !std::isfinite(value)) {
    throw core::ConfigError(key, fmt::format("must be a finite number > 0, got {}", value));
  }
}

void require_non_negative(const std::string& key, double value) {
  if (!(value >= 0) || !std::isfinite(value)) {
    throw core::ConfigError(key, fmt::format("must be a finite number >= 0, got {}", value));
  }
}

void require_at_least(const std::string& key, std::int64_t value, std::int64_t minimum) {
  if (value < minimum) throw core::ConfigError(key, fmt::format("must be >= {}, got {}", minimum, value));
}

void require_unit_interval(const std::string& key, double value) {
  if (!(value >= 0 && value <= 1)) throw core::ConfigError(key, fmt::format("must lie in [0,1], got {}", value));
}

}  // namespace sceneflow::train::detail
