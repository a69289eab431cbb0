#include "sceneflow/nn/flownet3d.hpp"

#include <ATen/ATen.h>
#include <ATen/CPUGeneratorImpl.h>

namespace sceneflow::nn {
namespace {

void check_cloud(const at::Tensor& pos, const char* name, std::int64_t min_points) {
  TORCH_CHECK(pos.defined(), "FlowNet3D: ", name, " is missing");
  TORCH_CHECK(pos.dim() == 3 && pos.size(2) == 3, "FlowNet3D: ", name, " must be [B,N,3], got ", pos.sizes());
  TORCH_CHECK(pos.scalar_type() == at::kFloat || pos.scalar_type() == at::kDouble, "FlowNet3D: ", name,
              " must be float32 or float64, got ", pos.scalar_type());
  TORCH_CHECK(pos.size(1) >= min_points, "FlowNet3D: ", name, " has ", pos.size(1),
              " points per cloud but the model samples sa1.npoint = ", min_points);
  TORCH_CHECK(at::isfinite(pos).all().item<bool>(), "FlowNet3D: ", name, " contains NaN or infinite coordinates");
}

at::Tensor checked_features(const at::Tensor& features, const at::Tensor& pos, std::int64_t channels,
                            const char* name) {
  if (channels == 0) return at::Tensor();
  if (!features.defined()) return at::zeros({pos.size(0), pos.size(1), channels}, pos.options());
  TORCH_CHECK(features.dim() == 3 && features.size(0) == pos.size(0) && features.size(1) == pos.size(1) &&
                  features.size(2) == channels,
              "FlowNet3D: ", name, " must be [", pos.size(0), ",", pos.size(1), ",", channels, "], got ",
              features.sizes());
  TORCH_CHECK(features.scalar_type() == pos.scalar_type(), "FlowNet3D: ", name, " must have the dtype of the points");
  TORCH_CHECK(at::isfinite(features).all().item<bool>(), "FlowNet3D: ", name, " contains NaN or infinite values");
  return features.contiguous();
}

}  // namespace

FlowNet3DImpl::FlowNet3DImpl(FlowNet3DOptions options) : options_(std::move(options)) {
  options_.validate();
  const double m = options_.bn_momentum(), eps = options_.bn_eps();
  const std::int64_t c1 = options_.sa1().mlp().back(), c2 = options_.sa2().mlp().back();
  const std::int64_t ce = options_.flow_embedding().mlp().back();
  const std::int64_t c3 = options_.sa3().mlp().back(), c4 = options_.sa4().mlp().back();
  sa1 = register_module("sa1", SetConv(options_.sa1(), options_.in_features(), m, eps));
  sa2 = register_module("sa2", SetConv(options_.sa2(), c1, m, eps));
  flow_embedding = register_module("flow_embedding", FlowEmbedding(options_.flow_embedding(), c2, m, eps));
  sa3 = register_module("sa3", SetConv(options_.sa3(), ce, m, eps));
  sa4 = register_module("sa4", SetConv(options_.sa4(), c3, m, eps));
  up1 = register_module("up1", SetUpConv(options_.up1(), c4, c3, m, eps));
  const std::int64_t u1 = options_.up1().mlp2().back();
  // The original feeds [frame-1 level-2 features, flow embedding] as the skip of up_sa_layer2.
  up2 = register_module("up2", SetUpConv(options_.up2(), u1, c2 + ce, m, eps));
  const std::int64_t u2 = options_.up2().mlp2().back();
  up3 = register_module("up3", SetUpConv(options_.up3(), u2, c1, m, eps));
  const std::int64_t u3 = options_.up3().mlp2().back();
  fp = register_module("fp", FeaturePropagation(options_.fp(), u3, options_.in_features(), m, eps));
  fc1 = register_module("fc1",
                        SharedMlp(SharedMlpOptions(options_.fp().back(), {options_.fc()}).bn_momentum(m).bn_eps(eps)));
  fc2 = register_module("fc2", SharedMlp(SharedMlpOptions(options_.fc(), {3}).batch_norm(false).relu(false)));
  if (options_.motion_gate()) {
    gate = register_module("gate", SharedMlp(SharedMlpOptions(options_.fc(), {1}).batch_norm(false).relu(false)));
  }
  reset_parameters(options_.init_seed());
}

void FlowNet3DImpl::reset_parameters(std::uint64_t seed) {
  at::Generator generator = at::detail::createCPUGenerator(seed);
  // Module order is fixed by construction, so the draw is reproducible.
  for (const auto& child : modules(/*include_self=*/false)) {
    if (auto* mlp = child->as<SharedMlpImpl>()) mlp->reset_parameters(generator);
  }
  if (gate) {
    at::NoGradGuard no_grad;
    gate->weight(0).zero_();
    gate->bias(0).fill_(kGateOpenLogit);
  }
}

void FlowNet3DImpl::set_bn_momentum(double momentum) {
  options_.bn_momentum(momentum);
  for (const auto& child : modules(/*include_self=*/false)) {
    if (auto* mlp = child->as<SharedMlpImpl>()) mlp->set_bn_momentum(momentum);
  }
}

at::Tensor FlowNet3DImpl::forward(const at::Tensor& pos1, const at::Tensor& pos2, const at::Tensor& features1,
                                  const at::Tensor& features2) {
  return forward_parts(pos1, pos2, features1, features2).flow;
}

FlowNet3DOutput FlowNet3DImpl::forward_parts(const at::Tensor& pos1, const at::Tensor& pos2,
                                             const at::Tensor& features1, const at::Tensor& features2) {
  const std::int64_t min_points = options_.sa1().npoint();
  check_cloud(pos1, "pos1", min_points);
  check_cloud(pos2, "pos2", min_points);
  TORCH_CHECK(pos1.size(0) == pos2.size(0), "FlowNet3D: pos1 and pos2 must have the same batch size, got ",
              pos1.size(0), " and ", pos2.size(0));
  TORCH_CHECK(pos1.scalar_type() == pos2.scalar_type() && pos1.device() == pos2.device(),
              "FlowNet3D: pos1 and pos2 must share dtype and device");
  const std::int64_t f = options_.in_features();
  const at::Tensor xyz1 = pos1.contiguous(), xyz2 = pos2.contiguous();
  const at::Tensor feat1 = checked_features(features1, xyz1, f, "features1");
  const at::Tensor feat2 = checked_features(features2, xyz2, f, "features2");

  // Both frames go through the same set-conv weights, each with its own batch statistics, as the original.
  // Outside training the statistics are fixed, so equal-sized frames run as one batch of 2B (larger GEMMs).
  SetConvOutput l1_f1, l2_f1, l1_f2, l2_f2;
  if (!is_training() && xyz1.size(1) == xyz2.size(1)) {
    const std::int64_t b = xyz1.size(0);
    const SetConvOutput l1 = sa1->forward(at::cat({xyz1, xyz2}, 0), f > 0 ? at::cat({feat1, feat2}, 0) : feat1);
    const SetConvOutput l2 = sa2->forward(l1.xyz, l1.features);
    l1_f1 = {l1.xyz.narrow(0, 0, b), l1.features.narrow(0, 0, b)};
    l1_f2 = {l1.xyz.narrow(0, b, b), l1.features.narrow(0, b, b)};
    l2_f1 = {l2.xyz.narrow(0, 0, b), l2.features.narrow(0, 0, b)};
    l2_f2 = {l2.xyz.narrow(0, b, b), l2.features.narrow(0, b, b)};
  } else {
    l1_f1 = sa1->forward(xyz1, feat1);
    l2_f1 = sa2->forward(l1_f1.xyz, l1_f1.features);
    l1_f2 = sa1->forward(xyz2, feat2);
    l2_f2 = sa2->forward(l1_f2.xyz, l1_f2.features);
  }

  const at::Tensor embedding = flow_embedding->forward(l2_f1.xyz, l2_f1.features, l2_f2.xyz, l2_f2.features);
  const SetConvOutput l3 = sa3->forward(l2_f1.xyz, embedding);
  const SetConvOutput l4 = sa4->forward(l3.xyz, l3.features);

  const at::Tensor u3 = up1->forward(l3.xyz, l4.xyz, l3.features, l4.features);
  const at::Tensor u2 = up2->forward(l2_f1.xyz, l3.xyz, at::cat({l2_f1.features, embedding}, 2), u3);
  const at::Tensor u1 = up3->forward(l1_f1.xyz, l2_f1.xyz, l1_f1.features, u2);
  const at::Tensor f0 = fp->forward(xyz1, l1_f1.xyz, feat1, u1);

  const std::int64_t batch = xyz1.size(0), n1 = xyz1.size(1);
  const at::Tensor rows = f0.reshape({batch * n1, f0.size(2)});
  const at::Tensor hidden = fc1->forward(rows);
  FlowNet3DOutput out;
  out.flow = fc2->forward(hidden).view({batch, n1, 3});
  if (gate) {
    out.gate_logit = gate->forward(gate_shapes_features_ ? hidden : hidden.detach()).view({batch, n1});
    out.flow = out.flow * at::sigmoid(out.gate_logit).unsqueeze(2);
  }
  return out;
}

}  // namespace sceneflow::nn
