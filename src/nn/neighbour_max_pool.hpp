#pragma once
// Max-pooling over the neighbours of each centre, with a compact argmax for the backward pass.

#include <ATen/core/Tensor.h>

#include <cstdint>

namespace sceneflow::nn::detail {

/// x: [G,K,C] (finite values) -> [G,C], max over K. Differentiable: the gradient goes to the first maximal neighbour of
/// each (g, c) (at::max's rule), using an int32 argmax instead of int64 indices.
at::Tensor neighbour_max_pool(const at::Tensor& x);

}  // namespace sceneflow::nn::detail
