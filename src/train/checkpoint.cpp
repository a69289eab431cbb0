#include "sceneflow/train/checkpoint.hpp"

#include <ATen/ATen.h>
#include <ATen/CPUGeneratorImpl.h>
#include <torch/optim/optimizer.h>
#include <torch/serialize/archive.h>

#include <vector>

#include "sceneflow/core/error.hpp"
#include "sceneflow/io/atomic_file.hpp"
#include "sceneflow/nn/torch_archive.hpp"

namespace sceneflow::train {

namespace {

std::string first_line(const std::string& text) { return text.substr(0, text.find('\n')); }

std::string torch_reason(const c10::Error& e) { return first_line(e.what_without_backtrace()); }

struct OpenedCheckpoint {
  torch::serialize::InputArchive archive;
  CheckpointInfo info;
};

std::string read_string(torch::serialize::InputArchive& archive, const char* key, const std::string& path) {
  c10::IValue value;
  if (!archive.try_read(key, value) || !value.isString()) {
    throw core::FileError(path, std::string("checkpoint without '") + key + "'");
  }
  return value.toStringRef();
}

nlohmann::json parse_json(const std::string& text, const char* what, const std::string& path) {
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw core::FileError(path, std::string("checkpoint ") + what + " is not valid JSON: " + e.what());
  }
}

void open_checkpoint(const std::string& path, OpenedCheckpoint& opened) {
  const std::vector<std::uint8_t> bytes = io::read_file_bytes(path);
  if (bytes.empty()) throw core::FileError(path, "empty file, not a checkpoint");
  nn::check_torch_archive(bytes.data(), bytes.size(), path, "checkpoint");
  try {
    opened.archive.load_from(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  } catch (const c10::Error& e) {
    throw core::FileError(path, "not a readable checkpoint (" + torch_reason(e) + ")");
  }
  try {
    c10::IValue format, version;
    if (!opened.archive.try_read("format", format) || !format.isString() || format.toStringRef() != kCheckpointFormat) {
      throw core::FileError(path, std::string("not a checkpoint (no '") + kCheckpointFormat + "' format tag)");
    }
    if (!opened.archive.try_read("version", version) || !version.isInt()) {
      throw core::FileError(path, "checkpoint without a version");
    }
    if (version.toInt() < 1 || version.toInt() > kCheckpointVersion) {
      throw core::FileError(path, "checkpoint version " + std::to_string(version.toInt()) +
                                      " is not supported (this build reads version " +
                                      std::to_string(kCheckpointVersion) + ")");
    }
    opened.info.config = parse_json(read_string(opened.archive, "config", path), "config", path);
    opened.info.state =
        TrainState::from_json(parse_json(read_string(opened.archive, "state", path), "state", path), path);
    try {
      opened.info.model_options = nn::flownet3d_options_from_json(
          parse_json(read_string(opened.archive, "model_options", path), "model options", path), "model");
    } catch (const core::ConfigError& e) {
      throw core::FileError(path, std::string("invalid model options: ") + e.what());
    }
  } catch (const c10::Error& e) {
    throw core::FileError(path, "corrupt checkpoint (" + torch_reason(e) + ")");
  }
}

}  // namespace

nlohmann::json TrainState::to_json() const {
  return {{"step", step},
          {"best_step", best_step},
          {"best_value", best_value},
          {"interval_sums", interval_sums},
          {"interval_counts", interval_counts},
          {"interval_steps", interval_steps}};
}

TrainState TrainState::from_json(const nlohmann::json& json, const std::string& path) {
  TrainState s;
  try {
    s.step = json.at("step").get<std::int64_t>();
    s.best_step = json.at("best_step").get<std::int64_t>();
    s.best_value = json.at("best_value").is_null() ? 0.0 : json.at("best_value").get<double>();
    s.interval_sums = json.at("interval_sums").get<std::map<std::string, double>>();
    if (json.contains("interval_counts")) {
      s.interval_counts = json.at("interval_counts").get<std::map<std::string, std::int64_t>>();
    } else {  // written before per-term counts existed: every term was in every step
      const auto steps = json.at("interval_steps").get<std::int64_t>();
      for (const auto& item : s.interval_sums) s.interval_counts[item.first] = steps;
    }
    s.interval_steps = json.at("interval_steps").get<std::int64_t>();
  } catch (const nlohmann::json::exception& e) {
    throw core::FileError(path, std::string("checkpoint state is incomplete: ") + e.what());
  }
  if (s.step < 0 || s.best_step < 0 || s.best_step > s.step || s.interval_steps < 0) {
    throw core::FileError(path, "checkpoint state is inconsistent");
  }
  return s;
}

void save_checkpoint(const std::string& path, const nn::FlowNet3D& model, const torch::optim::Optimizer& optimizer,
                     const TrainState& state, const nlohmann::json& config) {
  std::vector<std::uint8_t> bytes;
  try {
    torch::serialize::OutputArchive archive;
    archive.write("format", c10::IValue(std::string(kCheckpointFormat)));
    archive.write("version", c10::IValue(static_cast<std::int64_t>(kCheckpointVersion)));
    archive.write("config", c10::IValue(config.dump()));
    archive.write("state", c10::IValue(state.to_json().dump()));
    archive.write("model_options", c10::IValue(nn::flownet3d_options_to_json(model->options()).dump()));
    torch::serialize::OutputArchive weights;
    for (const auto& item : model->named_parameters(/*recurse=*/true)) {
      weights.write(item.key(), item.value().detach().cpu(), /*is_buffer=*/false);
    }
    for (const auto& item : model->named_buffers(/*recurse=*/true)) {
      weights.write(item.key(), item.value().detach().cpu(), /*is_buffer=*/true);
    }
    archive.write("model", weights);
    torch::serialize::OutputArchive optim;
    optimizer.save(optim);
    archive.write("optimizer", optim);
    archive.write("cpu_rng", at::detail::getDefaultCPUGenerator().get_state(), /*is_buffer=*/true);
    archive.save_to([&bytes](const void* data, std::size_t size) -> std::size_t {
      const auto* begin = static_cast<const std::uint8_t*>(data);
      bytes.insert(bytes.end(), begin, begin + size);
      return size;
    });
  } catch (const c10::Error& e) {
    throw core::FileError(path, "cannot serialise the checkpoint (" + torch_reason(e) + ")");
  }
  io::write_file_atomically(path, bytes);
}

CheckpointInfo read_checkpoint_info(const std::string& path) {
  OpenedCheckpoint opened;
  open_checkpoint(path, opened);
  return opened.info;
}

CheckpointInfo load_checkpoint(const std::string& path, nn::FlowNet3D& model, torch::optim::Optimizer& optimizer) {
  OpenedCheckpoint opened;
  open_checkpoint(path, opened);
  try {
    at::NoGradGuard no_grad;
    torch::serialize::InputArchive weights;
    if (!opened.archive.try_read("model", weights)) throw core::FileError(path, "checkpoint without weights");
    auto restore = [&](const std::string& key, at::Tensor& target, bool is_buffer) {
      at::Tensor stored;
      if (!weights.try_read(key, stored, is_buffer)) throw core::FileError(path, "missing tensor '" + key + "'");
      if (stored.sizes() != target.sizes()) {
        throw core::FileError(path, "tensor '" + key + "' has shape " + c10::str(stored.sizes()) +
                                        " but the model needs " + c10::str(target.sizes()) +
                                        " (a checkpoint of a model built with other options)");
      }
      target.copy_(stored);
    };
    for (auto& item : model->named_parameters(/*recurse=*/true)) restore(item.key(), item.value(), false);
    for (auto& item : model->named_buffers(/*recurse=*/true)) restore(item.key(), item.value(), true);
    torch::serialize::InputArchive optim;
    if (!opened.archive.try_read("optimizer", optim)) throw core::FileError(path, "checkpoint without optimiser state");
    optimizer.load(optim);
    at::Tensor rng;
    if (opened.archive.try_read("cpu_rng", rng, /*is_buffer=*/true)) {
      at::Generator generator = at::detail::getDefaultCPUGenerator();
      generator.set_state(rng);
    }
  } catch (const c10::Error& e) {
    throw core::FileError(path, "corrupt checkpoint (" + torch_reason(e) + ")");
  }
  return opened.info;
}

}  // namespace sceneflow::train
