#include "sceneflow/nn/flow_embedding.hpp"

#include <ATen/ATen.h>

#include "grouped_first_layer.hpp"
#include "sceneflow/ops/ball_query.hpp"
#include "sceneflow/ops/knn.hpp"

namespace sceneflow::nn {

FlowEmbeddingImpl::FlowEmbeddingImpl(FlowEmbeddingOptions options, std::int64_t channels, double bn_momentum,
                                     double bn_eps)
    : options_(std::move(options)), channels_(channels) {
  mlp = register_module("mlp", SharedMlp(SharedMlpOptions(2 * channels_ + 3, options_.mlp())
                                             .bn_momentum(bn_momentum)
                                             .bn_eps(bn_eps)));
}

at::Tensor FlowEmbeddingImpl::group(const at::Tensor& xyz1, const at::Tensor& xyz2) const {
  at::NoGradGuard no_grad;
  if (options_.knn()) return std::get<1>(ops::knn(xyz1, xyz2, options_.nsample()));
  return std::get<0>(ops::ball_query(xyz2, xyz1, options_.radius(), options_.nsample()));
}

at::Tensor FlowEmbeddingImpl::forward_grouped(const at::Tensor& xyz1, const at::Tensor& f1,
                                              const at::Tensor& xyz2, const at::Tensor& f2,
                                              const at::Tensor& idx) {
  detail::FirstLayerColumns columns;
  columns.neighbour_features = 0;
  columns.centre_features = channels_;
  columns.relative_xyz = 2 * channels_;
  return detail::grouped_mlp_max_pool(*mlp, idx, f2, f1, xyz2, xyz1, columns);
}

at::Tensor FlowEmbeddingImpl::forward(const at::Tensor& xyz1, const at::Tensor& f1, const at::Tensor& xyz2,
                                      const at::Tensor& f2) {
  TORCH_CHECK(xyz1.dim() == 3 && xyz1.size(2) == 3 && xyz2.dim() == 3 && xyz2.size(2) == 3 &&
                  xyz1.size(0) == xyz2.size(0),
              "FlowEmbedding: xyz1 and xyz2 must be [B,N1,3] and [B,N2,3], got ", xyz1.sizes(), " and ",
              xyz2.sizes());
  TORCH_CHECK(f1.dim() == 3 && f1.size(1) == xyz1.size(1) && f1.size(2) == channels_ && f2.dim() == 3 &&
                  f2.size(1) == xyz2.size(1) && f2.size(2) == channels_,
              "FlowEmbedding: f1 and f2 must have ", channels_, " channels per point, got ", f1.sizes(), " and ",
              f2.sizes());
  return forward_grouped(xyz1, f1, xyz2, f2, group(xyz1, xyz2));
}

}  // namespace sceneflow::nn
