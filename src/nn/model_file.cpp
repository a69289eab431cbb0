#include "sceneflow/nn/model_file.hpp"

#include <ATen/ATen.h>
#include <torch/serialize/archive.h>

#include <cstring>
#include <map>
#include <nlohmann/json.hpp>
#include <vector>

#include "sceneflow/core/error.hpp"
#include "sceneflow/io/atomic_file.hpp"
#include "sceneflow/nn/torch_archive.hpp"

namespace sceneflow::nn {
namespace {

std::string first_line(const std::string& text) { return text.substr(0, text.find('\n')); }

std::string torch_reason(const c10::Error& e) { return first_line(e.what_without_backtrace()); }

struct OpenedModelFile {
  torch::serialize::InputArchive archive;
  FlowNet3DOptions options;
};

OpenedModelFile open_model_file(const std::string& path) {
  const std::vector<std::uint8_t> bytes = io::read_file_bytes(path);
  if (bytes.empty()) throw core::FileError(path, "empty file, not a model file");
  check_torch_archive(bytes.data(), bytes.size(), path, "model file");
  OpenedModelFile opened;
  try {
    opened.archive.load_from(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  } catch (const c10::Error& e) {
    throw core::FileError(path, "not a readable model file (" + torch_reason(e) + ")");
  }
  c10::IValue format, version, options;
  try {
    if (!opened.archive.try_read("format", format) || !format.isString() || format.toStringRef() != kModelFormat) {
      throw core::FileError(path, std::string("not a model file (no '") + kModelFormat + "' format tag)");
    }
    if (!opened.archive.try_read("version", version) || !version.isInt()) {
      throw core::FileError(path, "model file without a version");
    }
    if (!opened.archive.try_read("options", options) || !options.isString()) {
      throw core::FileError(path, "model file without options");
    }
  } catch (const c10::Error& e) {
    throw core::FileError(path, "corrupt model file (" + torch_reason(e) + ")");
  }
  if (version.toInt() < 1 || version.toInt() > kModelFormatVersion) {
    throw core::FileError(path, "model file version " + std::to_string(version.toInt()) +
                                    " is not supported (this build reads version " +
                                    std::to_string(kModelFormatVersion) + ")");
  }
  try {
    opened.options = flownet3d_options_from_json(nlohmann::json::parse(options.toStringRef()), "options");
  } catch (const nlohmann::json::exception& e) {
    throw core::FileError(path, std::string("model options are not valid JSON: ") + e.what());
  } catch (const core::ConfigError& e) {
    throw core::FileError(path, std::string("invalid model options: ") + e.what());
  }
  return opened;
}

}  // namespace

void save_model(const FlowNet3D& model, const std::string& path) {
  torch::serialize::OutputArchive archive;
  archive.write("format", c10::IValue(std::string(kModelFormat)));
  archive.write("version", c10::IValue(static_cast<std::int64_t>(kModelFormatVersion)));
  archive.write("options", c10::IValue(flownet3d_options_to_json(model->options()).dump()));
  torch::serialize::OutputArchive state;
  // Always float32 on the CPU, whatever the model was trained in.
  const auto stored = [](const at::Tensor& t) {
    return t.is_floating_point() ? t.detach().to(at::kCPU, at::kFloat) : t.detach().cpu();
  };
  for (const auto& item : model->named_parameters(/*recurse=*/true)) {
    state.write(item.key(), stored(item.value()), /*is_buffer=*/false);
  }
  for (const auto& item : model->named_buffers(/*recurse=*/true)) {
    state.write(item.key(), stored(item.value()), /*is_buffer=*/true);
  }
  archive.write("state", state);
  std::vector<std::uint8_t> bytes;
  try {
    archive.save_to([&bytes](const void* data, std::size_t size) -> std::size_t {
      const auto* begin = static_cast<const std::uint8_t*>(data);
      bytes.insert(bytes.end(), begin, begin + size);
      return size;
    });
  } catch (const c10::Error& e) {
    throw core::FileError(path, "cannot serialise the model (" + torch_reason(e) + ")");
  }
  io::write_file_atomically(path, bytes);
}

FlowNet3DOptions read_model_options(const std::string& path) { return open_model_file(path).options; }

FlowNet3D load_model(const std::string& path) {
  OpenedModelFile opened = open_model_file(path);
  FlowNet3D model(opened.options);
  torch::serialize::InputArchive state;
  at::NoGradGuard no_grad;
  try {
    if (!opened.archive.try_read("state", state)) throw core::FileError(path, "model file without weights");
    auto restore = [&](const std::string& key, at::Tensor& target, bool is_buffer) {
      at::Tensor stored;
      if (!state.try_read(key, stored, is_buffer)) throw core::FileError(path, "missing tensor '" + key + "'");
      if (stored.sizes() != target.sizes()) {
        throw core::FileError(path, "tensor '" + key + "' has shape " + c10::str(stored.sizes()) +
                                        " but the stored options need " + c10::str(target.sizes()));
      }
      if (!stored.is_floating_point()) throw core::FileError(path, "tensor '" + key + "' is not floating point");
      if (!at::isfinite(stored).all().item<bool>()) {
        throw core::FileError(path, "tensor '" + key + "' holds NaN or infinite values");
      }
      target.copy_(stored);
    };
    for (auto& item : model->named_parameters(/*recurse=*/true)) restore(item.key(), item.value(), false);
    for (auto& item : model->named_buffers(/*recurse=*/true)) restore(item.key(), item.value(), true);
  } catch (const c10::Error& e) {
    throw core::FileError(path, "corrupt model file (" + torch_reason(e) + ")");
  }
  model->eval();
  return model;
}

}  // namespace sceneflow::nn
