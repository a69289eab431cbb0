#include "sceneflow/nn/set_upconv.hpp"

#include <ATen/ATen.h>

#include "grouped_first_layer.hpp"
#include "sceneflow/ops/ball_query.hpp"
#include "sceneflow/ops/group_points.hpp"
#include "sceneflow/ops/knn.hpp"

namespace sceneflow::nn {

SetUpConvImpl::SetUpConvImpl(SetUpConvOptions options, std::int64_t coarse_channels, std::int64_t fine_channels,
                             double bn_momentum, double bn_eps)
    : options_(std::move(options)), coarse_channels_(coarse_channels), fine_channels_(fine_channels) {
  std::int64_t pooled = coarse_channels_ + 3;
  if (!options_.mlp().empty()) {
    mlp = register_module("mlp", SharedMlp(SharedMlpOptions(coarse_channels_ + 3, options_.mlp())
                                               .bn_momentum(bn_momentum)
                                               .bn_eps(bn_eps)));
    pooled = options_.mlp().back();
  }
  mlp2 = register_module("mlp2", SharedMlp(SharedMlpOptions(pooled + fine_channels_, options_.mlp2())
                                               .bn_momentum(bn_momentum)
                                               .bn_eps(bn_eps)));
}

at::Tensor SetUpConvImpl::group(const at::Tensor& fine_xyz, const at::Tensor& coarse_xyz) const {
  at::NoGradGuard no_grad;
  if (options_.knn()) return std::get<1>(ops::knn(fine_xyz, coarse_xyz, options_.nsample()));
  return std::get<0>(ops::ball_query(coarse_xyz, fine_xyz, options_.radius(), options_.nsample()));
}

at::Tensor SetUpConvImpl::forward_grouped(const at::Tensor& fine_xyz, const at::Tensor& coarse_xyz,
                                          const at::Tensor& fine_features, const at::Tensor& coarse_features,
                                          const at::Tensor& idx) {
  const std::int64_t batch = idx.size(0), n = idx.size(1);
  at::Tensor pooled;
  if (mlp) {
    detail::FirstLayerColumns columns;
    columns.neighbour_features = 0;
    columns.relative_xyz = coarse_channels_;
    pooled = detail::grouped_mlp_max_pool(*mlp, idx, coarse_features, at::Tensor(), coarse_xyz, fine_xyz, columns);
  } else {
    // No MLP before pooling (the original's up_sa_layer1): pool the grouped inputs themselves.
    const at::Tensor rel = ops::group_points(coarse_xyz, idx) - fine_xyz.unsqueeze(2);
    const at::Tensor grouped = at::cat({ops::group_points(coarse_features, idx), rel}, 3);
    pooled = std::get<0>(at::max(grouped, 2));
  }
  at::Tensor joined = fine_channels_ > 0 ? at::cat({pooled, fine_features}, 2) : pooled;
  const at::Tensor out = mlp2->forward(joined.reshape({batch * n, joined.size(2)}));
  return out.view({batch, n, out.size(1)});
}

at::Tensor SetUpConvImpl::forward(const at::Tensor& fine_xyz, const at::Tensor& coarse_xyz,
                                  const at::Tensor& fine_features, const at::Tensor& coarse_features) {
  TORCH_CHECK(fine_xyz.dim() == 3 && fine_xyz.size(2) == 3 && coarse_xyz.dim() == 3 && coarse_xyz.size(2) == 3,
              "SetUpConv: fine_xyz and coarse_xyz must be [B,n,3] and [B,m,3], got ", fine_xyz.sizes(), " and ",
              coarse_xyz.sizes());
  TORCH_CHECK(coarse_features.dim() == 3 && coarse_features.size(1) == coarse_xyz.size(1) &&
                  coarse_features.size(2) == coarse_channels_,
              "SetUpConv: coarse_features must be [B,", coarse_xyz.size(1), ",", coarse_channels_, "], got ",
              coarse_features.sizes());
  if (fine_channels_ > 0) {
    TORCH_CHECK(fine_features.defined() && fine_features.dim() == 3 &&
                    fine_features.size(1) == fine_xyz.size(1) && fine_features.size(2) == fine_channels_,
                "SetUpConv: fine_features must be [B,", fine_xyz.size(1), ",", fine_channels_, "]");
  }
  return forward_grouped(fine_xyz, coarse_xyz, fine_features, coarse_features, group(fine_xyz, coarse_xyz));
}

}  // namespace sceneflow::nn
