#pragma once
// Strict reading of one JSON config object: typed keys, range checks, and an
// error naming the full key for anything unknown or malformed.

#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "sceneflow/core/error.hpp"
#include "sceneflow/sim/config_types.hpp"

namespace sceneflow::sim::detail {

class JsonFields {
 public:
  /// `prefix` is prepended to key names in errors ("world." -> "world.poles").
  JsonFields(const nlohmann::json& object, std::string prefix);

  void read(const char* key, double& value);
  void read(const char* key, std::int64_t& value);
  void read(const char* key, int& value);
  void read(const char* key, bool& value);
  void read(const char* key, std::string& value);
  void read(const char* key, Range& value);
  void read(const char* key, CountRange& value);
  void read(const char* key, std::vector<double>& value);
  bool has(const char* key) const { return object_.contains(key); }
  /// Marks a key read by other means as known.
  void mark(const char* key) { used_.insert(key); }
  /// The sub-object under `key` (must be an object), or null if absent.
  const nlohmann::json* object(const char* key);
  /// Throws core::ConfigError for the first key that no read() asked for.
  void finish() const;

  std::string name(const char* key) const { return prefix_ + key; }

 private:
  const nlohmann::json* find(const char* key);
  const nlohmann::json& object_;
  std::string prefix_;
  std::set<std::string> used_;
};

// Value checks shared by the config structs; each throws core::ConfigError(key, reason).
void require_positive(const std::string& key, double value);
void require_non_negative(const std::string& key, double value);
void require_probability(const std::string& key, double value);
void require_range(const std::string& key, const Range& value, double lo_bound, double hi_bound);
void require_counts(const std::string& key, const CountRange& value);

nlohmann::json to_json(const Range& r);
nlohmann::json to_json(const CountRange& r);

}  // namespace sceneflow::sim::detail
