#include "sceneflow/nn/set_conv.hpp"

#include <ATen/ATen.h>

#include "grouped_first_layer.hpp"
#include "sceneflow/ops/ball_query.hpp"
#include "sceneflow/ops/farthest_point_sample.hpp"
#include "sceneflow/ops/gather_points.hpp"
#include "sceneflow/ops/knn.hpp"

namespace sceneflow::nn {

SetConvImpl::SetConvImpl(SetConvOptions options, std::int64_t in_features, double bn_momentum, double bn_eps)
    : options_(std::move(options)), in_features_(in_features) {
  mlp = register_module("mlp", SharedMlp(SharedMlpOptions(3 + in_features_, options_.mlp())
                                             .bn_momentum(bn_momentum)
                                             .bn_eps(bn_eps)));
}

std::pair<at::Tensor, at::Tensor> SetConvImpl::sample_and_group(const at::Tensor& xyz) const {
  at::Tensor picked;
  {
    at::NoGradGuard no_grad;
    picked = ops::farthest_point_sample(xyz, options_.npoint());
  }
  // The sampled centres keep their gradient (as the original's gather_point): the relative coordinates of every
  // later layer depend on them, and the cycle loss differentiates the reverse pass with respect to its input
  // points. Only the choice of points (sampling and grouping) is constant.
  const at::Tensor centres = ops::gather_points(xyz, picked);
  at::NoGradGuard no_grad;
  at::Tensor idx;
  if (options_.knn()) {
    idx = std::get<1>(ops::knn(centres, xyz, options_.nsample()));
  } else {
    idx = std::get<0>(ops::ball_query(xyz, centres, options_.radius(), options_.nsample()));
  }
  return {centres, idx};
}

at::Tensor SetConvImpl::forward_grouped(const at::Tensor& xyz, const at::Tensor& features,
                                        const at::Tensor& centres, const at::Tensor& idx) {
  detail::FirstLayerColumns columns;
  columns.relative_xyz = 0;
  columns.neighbour_features = 3;
  return detail::grouped_mlp_max_pool(*mlp, idx, in_features_ > 0 ? features : at::Tensor(), at::Tensor(), xyz,
                                      centres, columns);
}

SetConvOutput SetConvImpl::forward(const at::Tensor& xyz, const at::Tensor& features) {
  TORCH_CHECK(xyz.dim() == 3 && xyz.size(2) == 3, "SetConv: xyz must be [B,N,3], got ", xyz.sizes());
  if (in_features_ > 0) {
    TORCH_CHECK(features.defined() && features.dim() == 3 && features.size(0) == xyz.size(0) &&
                    features.size(1) == xyz.size(1) && features.size(2) == in_features_,
                "SetConv: features must be [", xyz.size(0), ",", xyz.size(1), ",", in_features_, "], got ",
                features.defined() ? features.sizes() : at::IntArrayRef{});
  }
  auto [centres, idx] = sample_and_group(xyz);
  return {centres, forward_grouped(xyz, features, centres, idx)};
}

}  // namespace sceneflow::nn
