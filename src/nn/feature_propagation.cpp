#include "sceneflow/nn/feature_propagation.hpp"

#include <ATen/ATen.h>

#include "point_linear.hpp"
#include "sceneflow/ops/three_interpolate.hpp"

namespace sceneflow::nn {

FeaturePropagationImpl::FeaturePropagationImpl(std::vector<std::int64_t> channels, std::int64_t coarse_channels,
                                               std::int64_t fine_channels, double bn_momentum, double bn_eps)
    : coarse_channels_(coarse_channels), fine_channels_(fine_channels) {
  mlp = register_module("mlp", SharedMlp(SharedMlpOptions(coarse_channels_ + fine_channels_, std::move(channels))
                                             .bn_momentum(bn_momentum)
                                             .bn_eps(bn_eps)));
}

at::Tensor FeaturePropagationImpl::forward(const at::Tensor& fine_xyz, const at::Tensor& coarse_xyz,
                                           const at::Tensor& fine_features, const at::Tensor& coarse_features) {
  TORCH_CHECK(coarse_features.dim() == 3 && coarse_features.size(2) == coarse_channels_ &&
                  coarse_features.size(1) == coarse_xyz.size(1),
              "FeaturePropagation: coarse_features must be [B,", coarse_xyz.size(1), ",", coarse_channels_,
              "], got ", coarse_features.sizes());
  const std::int64_t batch = fine_xyz.size(0), n = fine_xyz.size(1), m = coarse_xyz.size(1);
  auto [w0, b0] = mlp->first_layer_map();
  // Interpolation is a convex combination (weights sum to 1), so W·interp(f) = interp(W·f): project the m
  // coarse points instead of the n > m interpolated copies; the bias goes with the fine side.
  const at::Tensor wc = w0.narrow(1, 0, coarse_channels_);
  const at::Tensor projected =
      detail::point_linear(coarse_features.reshape({batch * m, coarse_channels_}), wc, at::zeros_like(b0))
          .view({batch, m, w0.size(0)});
  at::Tensor z0 = ops::three_interpolate(fine_xyz, coarse_xyz, projected).reshape({batch * n, w0.size(0)});
  if (fine_channels_ > 0) {
    TORCH_CHECK(fine_features.defined() && fine_features.size(2) == fine_channels_,
                "FeaturePropagation: fine_features must have ", fine_channels_, " channels");
    const at::Tensor wf = w0.narrow(1, coarse_channels_, fine_channels_);
    z0 = z0 + detail::point_linear(fine_features.reshape({batch * n, fine_channels_}).contiguous(), wf, b0);
  } else {
    z0 = z0 + b0;
  }
  const at::Tensor out = mlp->forward_from_first_linear(z0);
  return out.view({batch, n, out.size(1)});
}

}  // namespace sceneflow::nn
