#include "sceneflow/nn/flownet3d_options.hpp"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <string>

#include "sceneflow/core/error.hpp"
#include "sceneflow/core/json_config.hpp"

namespace sceneflow::nn {
namespace {

using nlohmann::json;

void check_positive(std::int64_t value, const std::string& key) {
  if (value < 1) throw core::ConfigError(key, "must be >= 1, got " + std::to_string(value));
}

void check_radius(double value, const std::string& key) {
  if (!std::isfinite(value) || value <= 0.0) {
    throw core::ConfigError(key, "must be a finite number > 0, got " + std::to_string(value));
  }
}

void check_channels(const std::vector<std::int64_t>& mlp, const std::string& key, bool allow_empty) {
  if (mlp.empty() && !allow_empty) throw core::ConfigError(key, "must list at least one layer width");
  for (std::size_t i = 0; i < mlp.size(); ++i) {
    if (mlp[i] < 1) {
      throw core::ConfigError(
          key, "layer " + std::to_string(i) + " has width " + std::to_string(mlp[i]) + "; widths must be >= 1");
    }
  }
}

void validate_set_conv(const SetConvOptions& o, const std::string& key) {
  check_positive(o.npoint(), key + ".npoint");
  check_radius(o.radius(), key + ".radius");
  check_positive(o.nsample(), key + ".nsample");
  check_channels(o.mlp(), key + ".mlp", false);
}

void validate_up(const SetUpConvOptions& o, const std::string& key) {
  check_radius(o.radius(), key + ".radius");
  check_positive(o.nsample(), key + ".nsample");
  check_channels(o.mlp(), key + ".mlp", true);
  check_channels(o.mlp2(), key + ".mlp2", false);
}

void check_fewer(const SetConvOptions& coarse, const SetConvOptions& fine, const std::string& coarse_key,
                 const std::string& fine_key) {
  if (coarse.npoint() > fine.npoint()) {
    throw core::ConfigError(coarse_key + ".npoint", "must not exceed " + fine_key + ".npoint (" +
                                                        std::to_string(fine.npoint()) + "), got " +
                                                        std::to_string(coarse.npoint()));
  }
}

// Typed reads that name the key on a type mismatch instead of nlohmann's generic message.
template <typename T>
void read(const json& j, const char* name, T& out, const std::string& prefix) {
  const auto it = j.find(name);
  if (it == j.end()) return;
  const std::string key = prefix.empty() ? std::string(name) : prefix + "." + name;
  try {
    if constexpr (std::is_same_v<T, bool>) {
      if (!it->is_boolean()) throw core::ConfigError(key, "expected true or false");
    } else if constexpr (std::is_integral_v<T>) {
      if (!it->is_number_integer()) throw core::ConfigError(key, "expected an integer");
      if constexpr (std::is_unsigned_v<T>) {
        if (it->is_number_integer() && !it->is_number_unsigned() && it->template get<std::int64_t>() < 0) {
          throw core::ConfigError(key, "expected a non-negative integer");
        }
      }
    } else if constexpr (std::is_floating_point_v<T>) {
      if (!it->is_number()) throw core::ConfigError(key, "expected a number");
    } else {
      if (!it->is_array()) throw core::ConfigError(key, "expected an array of integers");
      for (const auto& v : *it) {
        if (!v.is_number_integer()) throw core::ConfigError(key, "expected an array of integers");
      }
    }
    out = it->template get<T>();
  } catch (const json::exception& e) {
    throw core::ConfigError(key, e.what());
  }
}

json set_conv_json(const SetConvOptions& o) {
  return json{
      {"npoint", o.npoint()}, {"radius", o.radius()}, {"nsample", o.nsample()}, {"mlp", o.mlp()}, {"knn", o.knn()}};
}

void read_set_conv(const json& j, SetConvOptions& o, const std::string& prefix) {
  core::reject_unknown_keys(j, {"npoint", "radius", "nsample", "mlp", "knn"}, prefix);
  read(j, "npoint", o.npoint(), prefix);
  read(j, "radius", o.radius(), prefix);
  read(j, "nsample", o.nsample(), prefix);
  read(j, "mlp", o.mlp(), prefix);
  read(j, "knn", o.knn(), prefix);
}

json up_json(const SetUpConvOptions& o) {
  return json{{"radius", o.radius()}, {"nsample", o.nsample()}, {"knn", o.knn()}, {"mlp", o.mlp()}, {"mlp2", o.mlp2()}};
}

void read_up(const json& j, SetUpConvOptions& o, const std::string& prefix) {
  core::reject_unknown_keys(j, {"radius", "nsample", "knn", "mlp", "mlp2"}, prefix);
  read(j, "radius", o.radius(), prefix);
  read(j, "nsample", o.nsample(), prefix);
  read(j, "knn", o.knn(), prefix);
  read(j, "mlp", o.mlp(), prefix);
  read(j, "mlp2", o.mlp2(), prefix);
}

}  // namespace

void FlowNet3DOptions::validate(const std::string& prefix) const {
  const std::string p = prefix.empty() ? std::string() : prefix + ".";
  if (in_features_ < 0) {
    throw core::ConfigError(p + "in_features", "must be >= 0, got " + std::to_string(in_features_));
  }
  validate_set_conv(sa1_, p + "sa1");
  validate_set_conv(sa2_, p + "sa2");
  validate_set_conv(sa3_, p + "sa3");
  validate_set_conv(sa4_, p + "sa4");
  check_fewer(sa2_, sa1_, p + "sa2", p + "sa1");
  check_fewer(sa3_, sa2_, p + "sa3", p + "sa2");
  check_fewer(sa4_, sa3_, p + "sa4", p + "sa3");
  check_radius(flow_embedding_.radius(), p + "flow_embedding.radius");
  check_positive(flow_embedding_.nsample(), p + "flow_embedding.nsample");
  check_channels(flow_embedding_.mlp(), p + "flow_embedding.mlp", false);
  validate_up(up1_, p + "up1");
  validate_up(up2_, p + "up2");
  validate_up(up3_, p + "up3");
  check_channels(fp_, p + "fp", false);
  check_positive(fc_, p + "fc");
  if (!(bn_momentum_ >= 0.0 && bn_momentum_ <= 1.0)) {
    throw core::ConfigError(p + "bn_momentum", "must lie in [0, 1], got " + std::to_string(bn_momentum_));
  }
  if (!(std::isfinite(bn_eps_) && bn_eps_ > 0.0)) {
    throw core::ConfigError(p + "bn_eps", "must be a finite number > 0, got " + std::to_string(bn_eps_));
  }
}

double original_bn_momentum(std::int64_t samples_seen, std::int64_t decay_step) {
  if (decay_step < 1) throw core::ConfigError("decay_step", "must be >= 1");
  const auto stage = static_cast<double>(std::max<std::int64_t>(samples_seen, 0) / decay_step);
  // TF: bn_decay = min(0.99, 1 - 0.5 * 0.5^stage); PyTorch momentum = 1 - bn_decay.
  return std::max(0.01, 0.5 * std::pow(0.5, stage));
}

nlohmann::json flownet3d_options_to_json(const FlowNet3DOptions& o) {
  json j;
  j["in_features"] = o.in_features();
  j["sa1"] = set_conv_json(o.sa1());
  j["sa2"] = set_conv_json(o.sa2());
  j["flow_embedding"] = json{{"radius", o.flow_embedding().radius()},
                             {"nsample", o.flow_embedding().nsample()},
                             {"knn", o.flow_embedding().knn()},
                             {"mlp", o.flow_embedding().mlp()}};
  j["sa3"] = set_conv_json(o.sa3());
  j["sa4"] = set_conv_json(o.sa4());
  j["up1"] = up_json(o.up1());
  j["up2"] = up_json(o.up2());
  j["up3"] = up_json(o.up3());
  j["fp"] = o.fp();
  j["fc"] = o.fc();
  j["bn_momentum"] = o.bn_momentum();
  j["bn_eps"] = o.bn_eps();
  j["init_seed"] = o.init_seed();
  // Written only when set, so the files of ungated models are unchanged.
  if (o.motion_gate()) j["motion_gate"] = true;
  return j;
}

FlowNet3DOptions flownet3d_options_from_json(const nlohmann::json& j, const std::string& prefix) {
  FlowNet3DOptions o;
  const std::string p = prefix.empty() ? std::string() : prefix + ".";
  core::reject_unknown_keys(j,
                            {"in_features", "sa1", "sa2", "flow_embedding", "sa3", "sa4", "up1", "up2", "up3", "fp",
                             "fc", "bn_momentum", "bn_eps", "init_seed", "motion_gate"},
                            prefix);
  const std::string base = prefix;
  auto sub = [&](const char* name) { return p + name; };
  read(j, "in_features", o.in_features(), base);
  if (j.contains("sa1")) read_set_conv(j.at("sa1"), o.sa1(), sub("sa1"));
  if (j.contains("sa2")) read_set_conv(j.at("sa2"), o.sa2(), sub("sa2"));
  if (j.contains("flow_embedding")) {
    const auto& fe = j.at("flow_embedding");
    const std::string key = sub("flow_embedding");
    core::reject_unknown_keys(fe, {"radius", "nsample", "knn", "mlp"}, key);
    read(fe, "radius", o.flow_embedding().radius(), key);
    read(fe, "nsample", o.flow_embedding().nsample(), key);
    read(fe, "knn", o.flow_embedding().knn(), key);
    read(fe, "mlp", o.flow_embedding().mlp(), key);
  }
  if (j.contains("sa3")) read_set_conv(j.at("sa3"), o.sa3(), sub("sa3"));
  if (j.contains("sa4")) read_set_conv(j.at("sa4"), o.sa4(), sub("sa4"));
  if (j.contains("up1")) read_up(j.at("up1"), o.up1(), sub("up1"));
  if (j.contains("up2")) read_up(j.at("up2"), o.up2(), sub("up2"));
  if (j.contains("up3")) read_up(j.at("up3"), o.up3(), sub("up3"));
  read(j, "fp", o.fp(), base);
  read(j, "fc", o.fc(), base);
  read(j, "bn_momentum", o.bn_momentum(), base);
  read(j, "bn_eps", o.bn_eps(), base);
  read(j, "init_seed", o.init_seed(), base);
  read(j, "motion_gate", o.motion_gate(), base);
  o.validate(prefix);
  return o;
}

void to_json(nlohmann::json& json, const FlowNet3DOptions& options) { json = flownet3d_options_to_json(options); }

void from_json(const nlohmann::json& json, FlowNet3DOptions& options) {
  options = flownet3d_options_from_json(json, "model");
}

}  // namespace sceneflow::nn
