#include "sceneflow/nn/tf_weights.hpp"

#include <ATen/ATen.h>

#include <cmath>
#include <functional>

#include "sceneflow/core/error.hpp"

namespace sceneflow::nn {
namespace {

// One TF variable and where it lives in the model. `layout` maps between the TF array and the tensor.
enum class Layout { kVector, kConv2d, kConv1d };

struct Binding {
  std::string name;
  at::Tensor tensor;  // shares storage with the model's parameter or buffer
  Layout layout;
};

std::vector<std::int64_t> tf_shape(const at::Tensor& t, Layout layout) {
  switch (layout) {
    case Layout::kVector:
      return {t.size(0)};
    case Layout::kConv2d:
      return {1, 1, t.size(1), t.size(0)};
    case Layout::kConv1d:
      return {1, t.size(1), t.size(0)};
  }
  return {};
}

// Conv layers of one shared MLP; `conv_name(i)` gives the TF scope of layer i.
void bind_mlp(std::vector<Binding>& out, SharedMlpImpl& mlp, const std::string& scope,
              const std::function<std::string(std::size_t)>& conv_name, Layout kernel) {
  for (std::size_t i = 0; i < mlp.num_layers(); ++i) {
    const std::string p = scope + (scope.empty() ? "" : "/") + conv_name(i);
    out.push_back({p + "/weights", mlp.weight(i), kernel});
    out.push_back({p + "/biases", mlp.bias(i), Layout::kVector});
    if (mlp.options().batch_norm()) {
      out.push_back({p + "/bn/beta", mlp.bn_bias(i), Layout::kVector});
      out.push_back({p + "/bn/gamma", mlp.bn_weight(i), Layout::kVector});
      out.push_back({p + "/bn/moving_mean", mlp.running_mean(i), Layout::kVector});
      out.push_back({p + "/bn/moving_variance", mlp.running_var(i), Layout::kVector});
    }
  }
}

std::vector<Binding> bindings(const FlowNet3D& holder) {
  // The bindings alias the parameters; the const holder still owns a mutable module.
  const std::shared_ptr<FlowNet3DImpl>& model = holder.ptr();
  std::vector<Binding> out;
  auto conv = [](std::size_t i) { return "conv" + std::to_string(i); };
  auto post = [](std::size_t i) { return "post-conv" + std::to_string(i); };
  // Scopes as in model_concat_upsa.py / pointnet_util.py; frame 2 reuses the 'sa1' variables.
  bind_mlp(out, *model->sa1->mlp, "sa1/layer1", conv, Layout::kConv2d);
  bind_mlp(out, *model->sa2->mlp, "sa1/layer2", conv, Layout::kConv2d);
  bind_mlp(out, *model->flow_embedding->mlp, "diff",
           [](std::size_t i) { return "conv_diff_" + std::to_string(i); }, Layout::kConv2d);
  bind_mlp(out, *model->sa3->mlp, "layer3", conv, Layout::kConv2d);
  bind_mlp(out, *model->sa4->mlp, "layer4", conv, Layout::kConv2d);
  const std::pair<SetUpConvImpl*, std::string> ups[] = {
      {model->up1.get(), "up_sa_layer1"}, {model->up2.get(), "up_sa_layer2"}, {model->up3.get(), "up_sa_layer3"}};
  for (const auto& [up, scope] : ups) {
    if (up->mlp) bind_mlp(out, *up->mlp, scope, conv, Layout::kConv2d);
    bind_mlp(out, *up->mlp2, scope, post, Layout::kConv2d);
  }
  bind_mlp(out, *model->fp->mlp, "fa_layer4", [](std::size_t i) { return "conv_" + std::to_string(i); },
           Layout::kConv2d);
  bind_mlp(out, *model->fc1, "", [](std::size_t) { return std::string("fc1"); }, Layout::kConv1d);
  bind_mlp(out, *model->fc2, "", [](std::size_t) { return std::string("fc2"); }, Layout::kConv1d);
  return out;
}

std::string shape_text(const std::vector<std::int64_t>& shape) {
  std::string s = "[";
  for (std::size_t i = 0; i < shape.size(); ++i) s += (i ? "," : "") + std::to_string(shape[i]);
  return s + "]";
}

}  // namespace

std::vector<std::string> tf_weight_names(const FlowNet3D& model) {
  std::vector<std::string> names;
  for (const auto& b : bindings(model)) names.push_back(b.name);
  return names;
}

io::NpzArchive export_tf_weights(const FlowNet3D& model) {
  at::NoGradGuard no_grad;
  io::NpzArchive arrays;
  for (const auto& b : bindings(model)) {
    at::Tensor t = b.tensor.detach().to(at::kCPU, at::kFloat);
    // TF kernels are [..., Cin, Cout]; ours are [Cout, Cin].
    if (b.layout != Layout::kVector) t = t.t();
    t = t.contiguous();
    std::vector<float> values(t.data_ptr<float>(), t.data_ptr<float>() + t.numel());
    arrays[b.name] = io::NpyArray::from_vector(std::move(values), tf_shape(b.tensor, b.layout));
  }
  return arrays;
}

void import_tf_weights(FlowNet3D& model, const io::NpzArchive& arrays, const std::string& name_for_errors) {
  const std::vector<Binding> targets = bindings(model);
  std::vector<at::Tensor> staged;
  staged.reserve(targets.size());
  // Check everything before touching the model, so that a bad file leaves it as it was.
  for (const auto& b : targets) {
    const auto it = arrays.find(b.name);
    if (it == arrays.end()) throw core::FileError(name_for_errors, "missing variable '" + b.name + "'");
    const io::NpyArray& array = it->second;
    if (!io::is_floating(array.dtype)) {
      throw core::FileError(name_for_errors, "variable '" + b.name + "' has dtype " + io::dtype_name(array.dtype) +
                                                 ", expected float32 or float64");
    }
    const std::vector<std::int64_t> expected = tf_shape(b.tensor, b.layout);
    if (array.shape != expected) {
      throw core::FileError(name_for_errors, "variable '" + b.name + "' has shape " + shape_text(array.shape) +
                                                 ", the model needs " + shape_text(expected));
    }
    std::vector<float> values = array.to_float32();
    for (float v : values) {
      if (!std::isfinite(v)) {
        throw core::FileError(name_for_errors, "variable '" + b.name + "' holds NaN or infinite values");
      }
    }
    at::Tensor t = at::from_blob(values.data(), {static_cast<std::int64_t>(values.size())}, at::kFloat).clone();
    if (b.layout == Layout::kVector) {
      staged.push_back(t);
    } else {
      staged.push_back(t.view({b.tensor.size(1), b.tensor.size(0)}).t().contiguous());
    }
  }
  at::NoGradGuard no_grad;
  for (std::size_t i = 0; i < targets.size(); ++i) {
    at::Tensor target = targets[i].tensor;
    target.copy_(staged[i].view(target.sizes()));
  }
}

void write_tf_weights(const FlowNet3D& model, const std::string& path) {
  io::write_npz(path, export_tf_weights(model), /*compress=*/true);
}

void read_tf_weights(FlowNet3D& model, const std::string& path) {
  import_tf_weights(model, io::read_npz(path), path);
}

}  // namespace sceneflow::nn
