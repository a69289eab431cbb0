#pragma once
/// Every size of the FlowNet3D model (Liu et al., CVPR 2019, variant `model_concat_upsa`), with the
/// original's values as defaults, so that a smaller or faster variant is a configuration change.

#include <torch/arg.h>

#include <cstdint>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

namespace sceneflow::nn {

/// A set-conv (PointNet++ set abstraction) level: `npoint` centres by farthest point sampling, `nsample`
/// neighbours each (ball query of `radius`, or k-NN when `knn`), a shared MLP on
/// [neighbour xyz - centre xyz, neighbour features], max-pooled over the neighbours.
struct SetConvOptions {
  SetConvOptions(std::int64_t npoint, double radius, std::int64_t nsample, std::vector<std::int64_t> mlp)
      : npoint_(npoint), radius_(radius), nsample_(nsample), mlp_(std::move(mlp)) {}
  TORCH_ARG(std::int64_t, npoint);
  TORCH_ARG(double, radius);
  TORCH_ARG(std::int64_t, nsample);
  TORCH_ARG(std::vector<std::int64_t>, mlp);
  /// The original groups set-conv neighbourhoods by ball query.
  TORCH_ARG(bool, knn) = false;
};

/// The flow embedding layer: for each frame-1 point, `nsample` frame-2 neighbours (k-NN, or ball query of
/// `radius` when !knn), a shared MLP on [f2 (neighbour), f1 (centre), xyz2 - xyz1], max-pooled.
struct FlowEmbeddingOptions {
  /// The original passes radius 5.0 but its k-NN mode ignores it.
  TORCH_ARG(double, radius) = 5.0;
  TORCH_ARG(std::int64_t, nsample) = 64;
  TORCH_ARG(bool, knn) = true;
  TORCH_ARG(std::vector<std::int64_t>, mlp) = std::vector<std::int64_t>{128, 128, 128};
};

/// A set-upconv level: for each fine point, `nsample` coarse neighbours (k-NN, or ball query of `radius`),
/// MLP `mlp` on [coarse features, coarse xyz - fine xyz] (may be empty: plain max-pool), max-pooled,
/// concatenated with the fine level's skip features, then MLP `mlp2`.
struct SetUpConvOptions {
  SetUpConvOptions(double radius, std::vector<std::int64_t> mlp, std::vector<std::int64_t> mlp2)
      : radius_(radius), mlp_(std::move(mlp)), mlp2_(std::move(mlp2)) {}
  /// Only used when !knn; the original passes 2.4, 1.2, 0.6 and ignores them in its k-NN mode.
  TORCH_ARG(double, radius);
  TORCH_ARG(std::vector<std::int64_t>, mlp);
  TORCH_ARG(std::vector<std::int64_t>, mlp2);
  TORCH_ARG(std::int64_t, nsample) = 8;
  TORCH_ARG(bool, knn) = true;
};

/// The whole model. Defaults reproduce `model_concat_upsa` of github.com/xingyul/flownet3d.
struct FlowNet3DOptions {
  /// Channels of the optional per-point input features (colour, intensity); 0 for none. The original feeds
  /// RGB on FlyingThings3D and zeros on KITTI; the flying pre-training config (configs/train/pretrain-flying-small.json)
  /// feeds colours, every other shipped config zeros.
  TORCH_ARG(std::int64_t, in_features) = 3;
  TORCH_ARG(SetConvOptions, sa1) = SetConvOptions(1024, 0.5, 16, {32, 32, 64});
  TORCH_ARG(SetConvOptions, sa2) = SetConvOptions(256, 1.0, 16, {64, 64, 128});
  TORCH_ARG(FlowEmbeddingOptions, flow_embedding) = FlowEmbeddingOptions();
  TORCH_ARG(SetConvOptions, sa3) = SetConvOptions(64, 2.0, 8, {128, 128, 256});
  TORCH_ARG(SetConvOptions, sa4) = SetConvOptions(16, 4.0, 8, {256, 256, 512});
  TORCH_ARG(SetUpConvOptions, up1) = SetUpConvOptions(2.4, {}, {256, 256});
  TORCH_ARG(SetUpConvOptions, up2) = SetUpConvOptions(1.2, {128, 128, 256}, {256});
  TORCH_ARG(SetUpConvOptions, up3) = SetUpConvOptions(0.6, {128, 128, 256}, {256});
  /// Feature propagation to every input point (three-NN interpolation + MLP).
  TORCH_ARG(std::vector<std::int64_t>, fp) = std::vector<std::int64_t>{256, 256};
  /// Width of the conv+BN+ReLU layer before the 3-channel output layer.
  TORCH_ARG(std::int64_t, fc) = 128;
  /// PyTorch convention: running = (1 - momentum) * running + momentum * batch. TF's decay d is 1 - momentum;
  /// the original's tf_util falls back to d = 0.9 (momentum 0.1) when no schedule is given.
  TORCH_ARG(double, bn_momentum) = 0.1;
  /// tf.contrib.layers.batch_norm's default epsilon.
  TORCH_ARG(double, bn_eps) = 1e-3;
  /// Seed of the Xavier-uniform weight initialisation.
  TORCH_ARG(std::uint64_t, init_seed) = 0;
  /// Not in the original. A motion gate: a second output layer beside the 3-channel one gives each point a
  /// logit, and the flow is the 3-channel output times its sigmoid, so a point can be given exactly no motion.
  /// Meant for residual flow after ego-motion compensation, where most points do not move; trained by the
  /// objective's gate term (objective.w_gate).
  TORCH_ARG(bool, motion_gate) = false;

 public:
  /// Throws core::ConfigError naming the first invalid key ("model.sa2.npoint: ...").
  void validate(const std::string& prefix = "model") const;
};

/// The original's batch-norm momentum schedule (train.py: decay 0.5 rising by halves of (1 - decay) every
/// `decay_step` samples, clipped at 0.99), as PyTorch momentum (1 - decay), for `samples_seen` training samples.
double original_bn_momentum(std::int64_t samples_seen, std::int64_t decay_step = 200000);

/// JSON of every option, nested as {"in_features": 3, "sa1": {"npoint": 1024, ...}, ...}.
nlohmann::json flownet3d_options_to_json(const FlowNet3DOptions& options);

/// Options from JSON; missing keys keep their defaults. Throws core::ConfigError naming the key
/// ("<prefix>.sa1.npoint") on an unknown key, a wrong type or an invalid value.
FlowNet3DOptions flownet3d_options_from_json(const nlohmann::json& json, const std::string& prefix = "model");

/// nlohmann::json adapters (the key prefix in error messages is "model").
void to_json(nlohmann::json& json, const FlowNet3DOptions& options);
void from_json(const nlohmann::json& json, FlowNet3DOptions& options);

}  // namespace sceneflow::nn
