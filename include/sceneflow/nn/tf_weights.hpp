#pragma once
/// Weights as named arrays following the original TensorFlow variables of `model_concat_upsa`
/// ("sa1/layer1/conv0/weights" [1,1,Cin,Cout], ".../biases", ".../bn/gamma", ...; see docs/model.md), so that
/// the authors' released checkpoint, dumped to .npz, loads into this model, and back.

#include <string>
#include <vector>

#include "sceneflow/io/npz.hpp"
#include "sceneflow/nn/flownet3d.hpp"

namespace sceneflow::nn {

/// Every variable of `model` under its TF name, float32, in TF layout (conv kernels [1,1,Cin,Cout], the
/// fc1/fc2 conv1d kernels [1,Cin,Cout]).
io::NpzArchive export_tf_weights(const FlowNet3D& model);

/// The TF names `model` expects, in a fixed order.
std::vector<std::string> tf_weight_names(const FlowNet3D& model);

/// Copies every expected variable from `arrays` (float32 or float64) into `model`. Names not used by the model
/// (optimizer slots, the global step) are ignored. Throws core::FileError naming `name_for_errors` and the
/// variable for a missing variable, a wrong shape, a non-float dtype or a non-finite value; the model is left
/// unchanged on error.
void import_tf_weights(FlowNet3D& model, const io::NpzArchive& arrays, const std::string& name_for_errors);

/// export_tf_weights() written to an .npz file. Throws core::FileError.
void write_tf_weights(const FlowNet3D& model, const std::string& path);

/// import_tf_weights() from an .npz file. Throws core::FileError naming `path`.
void read_tf_weights(FlowNet3D& model, const std::string& path);

}  // namespace sceneflow::nn
