#pragma once
/// Model files: one file holds everything inference needs — a format tag, a version, the options (JSON) the
/// model was built with, and every parameter and buffer (torch::serialize archive).

#include <string>

#include "sceneflow/nn/flownet3d.hpp"
#include "sceneflow/nn/flownet3d_options.hpp"

namespace sceneflow::nn {

/// The format tag stored in every model file.
inline constexpr const char* kModelFormat = "sceneflow.flownet3d";
/// The newest model-file version this build reads and the one it writes.
inline constexpr int kModelFormatVersion = 1;

/// Writes `model` (on any device; stored as CPU tensors) to `path` atomically. Throws core::FileError.
void save_model(const FlowNet3D& model, const std::string& path);

/// Reads a model file written by save_model(); the model is built from the stored options, on the CPU, in
/// eval mode. Throws core::FileError naming `path` for a missing, truncated, corrupt or foreign file, a newer
/// version, invalid options, or a missing or mis-shaped tensor.
FlowNet3D load_model(const std::string& path);

/// Only the options stored in a model file (same errors as load_model()).
FlowNet3DOptions read_model_options(const std::string& path);

}  // namespace sceneflow::nn
