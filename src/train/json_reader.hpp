#pragma once
// Strict, typed reading of one JSON config object: every error names the full key.

#include <cstdint>
#include <nlohmann/json.hpp>
#include <set>
#include <string>

namespace sceneflow::train::detail {

class JsonReader {
 public:
  /// `prefix` names the object in errors ("optim" -> "optim.lr"); `json` must be an object.
  JsonReader(const nlohmann::json& json, std::string prefix);

  void read(const char* key, double& value);
  void read(const char* key, std::int64_t& value);
  void read(const char* key, std::uint64_t& value);
  void read(const char* key, bool& value);
  void read(const char* key, std::string& value);
  /// The value under `key` (marked as known), or nullptr when absent.
  const nlohmann::json* get(const char* key);
  /// Throws core::ConfigError for the first key no read()/get() asked for.
  void finish() const;
  std::string name(const char* key) const;

 private:
  const nlohmann::json* find(const char* key);
  const nlohmann::json& json_;
  std::string prefix_;
  std::set<std::string> known_;
};

// Range checks; each throws core::ConfigError(key, reason).
void require_positive(const std::string& key, double value);
void require_non_negative(const std::string& key, double value);
void require_at_least(const std::string& key, std::int64_t value, std::int64_t minimum);
void require_unit_interval(const std::string& key, double value);

}  // namespace sceneflow::train::detail
