#include "grouped_first_layer.hpp"

#include <ATen/ATen.h>

#include <vector>

#include "fused_grouped_mlp.hpp"
#include "gather_add.hpp"
#include "point_linear.hpp"

namespace sceneflow::nn::detail {
namespace {

// [B,P,C] rows times a [Cout,C] block -> [B,P,Cout].
at::Tensor project(const at::Tensor& points, const at::Tensor& w, const at::Tensor& b) {
  const auto sizes = points.sizes();
  at::Tensor y = point_linear(points.reshape({sizes[0] * sizes[1], sizes[2]}), w, b);
  return y.view({sizes[0], sizes[1], w.size(0)});
}

}  // namespace

std::pair<at::Tensor, at::Tensor> first_layer_projections(const at::Tensor& w, const at::Tensor& b,
                                                          std::int64_t batch, std::int64_t centres,
                                                          const at::Tensor& neighbour_features,
                                                          const at::Tensor& centre_features,
                                                          const at::Tensor& neighbour_xyz,
                                                          const at::Tensor& centre_xyz,
                                                          const FirstLayerColumns& columns) {
  const std::int64_t cout = w.size(0);
  std::vector<at::Tensor> neighbour_inputs, neighbour_blocks, centre_inputs, centre_blocks;
  if (columns.neighbour_features >= 0 && neighbour_features.defined() && neighbour_features.size(2) > 0) {
    neighbour_inputs.push_back(neighbour_features);
    neighbour_blocks.push_back(w.narrow(1, columns.neighbour_features, neighbour_features.size(2)));
  }
  if (columns.centre_features >= 0 && centre_features.defined() && centre_features.size(2) > 0) {
    centre_inputs.push_back(centre_features);
    centre_blocks.push_back(w.narrow(1, columns.centre_features, centre_features.size(2)));
  }
  if (columns.relative_xyz >= 0) {
    const at::Tensor wx = w.narrow(1, columns.relative_xyz, 3);
    neighbour_inputs.push_back(neighbour_xyz);
    neighbour_blocks.push_back(wx);
    centre_inputs.push_back(centre_xyz);
    centre_blocks.push_back(-wx);
  }
  TORCH_CHECK(!neighbour_inputs.empty(), "grouped_first_layer: no neighbour input");
  const at::Tensor per_neighbour = project(at::cat(neighbour_inputs, 2), at::cat(neighbour_blocks, 1),
                                           at::zeros({cout}, w.options()));
  at::Tensor per_centre;
  if (centre_inputs.empty()) {
    per_centre = b.view({1, 1, cout}).expand({batch, centres, cout});
  } else {
    per_centre = project(at::cat(centre_inputs, 2), at::cat(centre_blocks, 1), b);
  }
  return {per_neighbour, per_centre};
}

at::Tensor grouped_first_layer(const at::Tensor& w, const at::Tensor& b, const at::Tensor& idx,
                               const at::Tensor& neighbour_features, const at::Tensor& centre_features,
                               const at::Tensor& neighbour_xyz, const at::Tensor& centre_xyz,
                               const FirstLayerColumns& columns, bool relu) {
  const std::int64_t batch = idx.size(0), centres = idx.size(1), k = idx.size(2);
  auto [per_neighbour, per_centre] = first_layer_projections(w, b, batch, centres, neighbour_features,
                                                             centre_features, neighbour_xyz, centre_xyz, columns);
  return gather_add(per_neighbour, per_centre, idx, relu).view({batch * centres * k, w.size(0)});
}

at::Tensor grouped_mlp_max_pool(SharedMlpImpl& mlp, const at::Tensor& idx, const at::Tensor& neighbour_features,
                                const at::Tensor& centre_features, const at::Tensor& neighbour_xyz,
                                const at::Tensor& centre_xyz, const FirstLayerColumns& columns) {
  const std::int64_t batch = idx.size(0), centres = idx.size(1), k = idx.size(2);
  auto [w0, b0] = mlp.first_layer_map();
  if (can_fuse_grouped_mlp(mlp, neighbour_xyz)) {
    auto [per_neighbour, per_centre] = first_layer_projections(
        w0, b0, batch, centres, neighbour_features, centre_features, neighbour_xyz, centre_xyz, columns);
    return fused_grouped_mlp(mlp, per_neighbour, per_centre, idx);
  }
  const bool fuse = can_fuse_first_relu(mlp.first_layer_is_affine());
  const at::Tensor z0 = grouped_first_layer(w0, b0, idx, neighbour_features, centre_features, neighbour_xyz,
                                            centre_xyz, columns, fuse);
  // ReLU commutes with max, so the last one runs on the pooled values only.
  return mlp.forward_from_first_linear_max_pool(z0, k, fuse).view({batch, centres, -1});
}

bool can_fuse_first_relu(bool first_layer_is_affine) {
  return first_layer_is_affine && !at::GradMode::is_enabled();
}

}  // namespace sceneflow::nn::detail
