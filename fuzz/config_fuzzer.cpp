// Feeds arbitrary bytes to the JSON configuration readers: the first line is a command-line override
// ("key=value", applied as --set does), the rest a config file, read as a training config (train --config) and
// as a simulator dataset spec (simulate --config). core::Error is the answer to bad input; anything else (a
// JSON library exception, std::out_of_range from a number) escapes and is a finding. A training config that
// reads is written back and read again: the second reading must give the same config.

#include <cstdint>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <string>

#include "sceneflow/core/error.hpp"
#include "sceneflow/core/json_config.hpp"
#include "sceneflow/sim/dataset.hpp"
#include "sceneflow/train/train_config.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace core = sceneflow::core;
  const std::string text(reinterpret_cast<const char*>(data), size);
  const std::size_t newline = text.find('\n');
  const std::string assignment = newline == std::string::npos ? std::string() : text.substr(0, newline);
  nlohmann::json config;
  try {
    config = core::parse_json_config(newline == std::string::npos ? text : text.substr(newline + 1), "fuzz.json");
  } catch (const core::FileError&) {
    return 0;
  }
  if (!assignment.empty()) {
    try {
      core::apply_override(config, assignment);
    } catch (const core::Error&) {
    }
  }
  try {
    const sceneflow::train::TrainConfig read = sceneflow::train::train_config_from_json(config);
    const nlohmann::json written = sceneflow::train::train_config_to_json(read);
    if (sceneflow::train::train_config_to_json(sceneflow::train::train_config_from_json(written)) != written) {
      std::abort();
    }
  } catch (const core::Error&) {
  }
  for (auto preset : {sceneflow::sim::DatasetPreset::kKittiLike, sceneflow::sim::DatasetPreset::kNuscenesLike,
                      sceneflow::sim::DatasetPreset::kFlying}) {
    try {
      sceneflow::sim::DatasetSpec spec = sceneflow::sim::DatasetSpec::defaults(preset);
      spec.apply_json(config);
    } catch (const core::Error&) {
    }
  }
  return 0;
}
