#include "json_fields.hpp"

#include <cmath>
#include <limits>

#include <fmt/core.h>

namespace sceneflow::sim::detail {

using nlohmann::json;

JsonFields::JsonFields(const json& object, std::string prefix) : object_(object), prefix_(std::move(prefix)) {
  if (!object_.is_object()) {
    std::string where = prefix_.empty() ? "config" : prefix_.substr(0, prefix_.size() - 1);
    throw core::ConfigError(where, std::string("expected a JSON object, got ") + object_.type_name());
  }
}

const json* JsonFields::find(const char* key) {
  used_.insert(key);
  auto it = object_.find(key);
  return it == object_.end() ? nullptr : &*it;
}

namespace {
double as_finite_number(const std::string& key, const json& v) {
  if (!v.is_number()) throw core::ConfigError(key, std::string("expected a number, got ") + v.type_name());
  const double d = v.get<double>();
  if (!std::isfinite(d)) throw core::ConfigError(key, "must be finite");
  return d;
}
std::int64_t as_integer(const std::string& key, const json& v) {
  if (v.is_number_integer()) return v.get<std::int64_t>();
  if (v.is_number_float()) {
    const double d = v.get<double>();
    if (std::isfinite(d) && d == std::floor(d) && std::abs(d) < 9e15) return static_cast<std::int64_t>(d);
  }
  throw core::ConfigError(key, std::string("expected an integer, got ") + (v.is_number() ? v.dump() : v.type_name()));
}
}  // namespace

void JsonFields::read(const char* key, double& value) {
  if (const json* v = find(key)) value = as_finite_number(name(key), *v);
}

void JsonFields::read(const char* key, std::int64_t& value) {
  if (const json* v = find(key)) value = as_integer(name(key), *v);
}

void JsonFields::read(const char* key, int& value) {
  if (const json* v = find(key)) {
    const std::int64_t i = as_integer(name(key), *v);
    if (i < std::numeric_limits<int>::min() || i > std::numeric_limits<int>::max()) {
      throw core::ConfigError(name(key), "out of range: " + std::to_string(i));
    }
    value = static_cast<int>(i);
  }
}

void JsonFields::read(const char* key, bool& value) {
  if (const json* v = find(key)) {
    if (!v->is_boolean()) throw core::ConfigError(name(key), std::string("expected true or false, got ") + v->type_name());
    value = v->get<bool>();
  }
}

void JsonFields::read(const char* key, std::string& value) {
  if (const json* v = find(key)) {
    if (!v->is_string()) throw core::ConfigError(name(key), std::string("expected a string, got ") + v->type_name());
    value = v->get<std::string>();
  }
}

void JsonFields::read(const char* key, Range& value) {
  const json* v = find(key);
  if (!v) return;
  if (v->is_number()) {
    value.lo = value.hi = as_finite_number(name(key), *v);
  } else if (v->is_array() && v->size() == 2) {
    value.lo = as_finite_number(name(key) + "[0]", (*v)[0]);
    value.hi = as_finite_number(name(key) + "[1]", (*v)[1]);
  } else {
    throw core::ConfigError(name(key), "expected [lo, hi] or a number, got " + v->dump());
  }
  if (value.lo > value.hi) {
    throw core::ConfigError(name(key), fmt::format("lower bound {} exceeds upper bound {}", value.lo, value.hi));
  }
}

void JsonFields::read(const char* key, CountRange& value) {
  const json* v = find(key);
  if (!v) return;
  if (v->is_number()) {
    value.lo = value.hi = as_integer(name(key), *v);
  } else if (v->is_array() && v->size() == 2) {
    value.lo = as_integer(name(key) + "[0]", (*v)[0]);
    value.hi = as_integer(name(key) + "[1]", (*v)[1]);
  } else {
    throw core::ConfigError(name(key), "expected [lo, hi] or an integer, got " + v->dump());
  }
  if (value.lo > value.hi) {
    throw core::ConfigError(name(key), fmt::format("lower bound {} exceeds upper bound {}", value.lo, value.hi));
  }
}

void JsonFields::read(const char* key, std::vector<double>& value) {
  const json* v = find(key);
  if (!v) return;
  if (!v->is_array()) throw core::ConfigError(name(key), std::string("expected an array, got ") + v->type_name());
  value.clear();
  for (std::size_t i = 0; i < v->size(); ++i) {
    value.push_back(as_finite_number(name(key) + "[" + std::to_string(i) + "]", (*v)[i]));
  }
}

const json* JsonFields::object(const char* key) {
  const json* v = find(key);
  if (v && !v->is_object()) {
    throw core::ConfigError(name(key), std::string("expected a JSON object, got ") + v->type_name());
  }
  return v;
}

void JsonFields::finish() const {
  for (auto it = object_.begin(); it != object_.end(); ++it) {
    if (!used_.count(it.key())) throw core::ConfigError(prefix_ + it.key(), "unknown key");
  }
}

void require_positive(const std::string& key, double value) {
  if (!(value > 0.0)) throw core::ConfigError(key, fmt::format("must be > 0, got {}", value));
}
void require_non_negative(const std::string& key, double value) {
  if (!(value >= 0.0)) throw core::ConfigError(key, fmt::format("must be >= 0, got {}", value));
}
void require_probability(const std::string& key, double value) {
  if (!(value >= 0.0 && value <= 1.0)) throw core::ConfigError(key, fmt::format("must be in [0, 1], got {}", value));
}
void require_range(const std::string& key, const Range& value, double lo_bound, double hi_bound) {
  if (!(value.lo <= value.hi)) {
    throw core::ConfigError(key, fmt::format("lower bound {} exceeds upper bound {}", value.lo, value.hi));
  }
  if (!(value.lo >= lo_bound && value.hi <= hi_bound)) {
    throw core::ConfigError(key, fmt::format("[{}, {}] must lie within [{}, {}]", value.lo, value.hi, lo_bound, hi_bound));
  }
}
void require_counts(const std::string& key, const CountRange& value) {
  if (value.lo < 0) throw core::ConfigError(key, fmt::format("count must be >= 0, got {}", value.lo));
  if (value.lo > value.hi) {
    throw core::ConfigError(key, fmt::format("lower bound {} exceeds upper bound {}", value.lo, value.hi));
  }
}

json to_json(const Range& r) { return json::array({r.lo, r.hi}); }
json to_json(const CountRange& r) { return json::array({r.lo, r.hi}); }

}  // namespace sceneflow::sim::detail
