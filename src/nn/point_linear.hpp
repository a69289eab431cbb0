#pragma once
// The per-point linear map every shared MLP is made of (a 1x1 convolution in the original).

#include <ATen/core/Tensor.h>

namespace sceneflow::nn::detail {

/// y = x·wᵀ + b. x: [R,Cin], w: [Cout,Cin], b: [Cout], one dtype; returns [R,Cout] contiguous.
/// Differentiable w.r.t. all three. float32 CPU rows run as a oneDNN 1x1 convolution over the channels-last
/// view of x (no copy): it is 2-3x faster than BLAS sgemm here in both directions.
at::Tensor point_linear(const at::Tensor& x, const at::Tensor& w, const at::Tensor& b);

}  // namespace sceneflow::nn::detail
