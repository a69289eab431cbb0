#pragma once
// Training-mode batch norm over rows [R,C] (statistics per channel over all R rows), optionally fused with the
// ReLU that follows it, in as few passes over memory as the math allows.

#include <ATen/core/Tensor.h>

#include <cstdint>

namespace sceneflow::nn::detail {

/// y = relu?(gamma * (x - mean) / sqrt(var + eps) + beta) with the batch mean and biased variance of x [R,C]
/// (R >= 2); updates running_mean/running_var in place with `momentum` (PyTorch convention, unbiased
/// variance). Differentiable w.r.t. x, gamma and beta. Returns [R,C] contiguous.
at::Tensor batch_norm_relu(const at::Tensor& x, const at::Tensor& gamma, const at::Tensor& beta,
                           at::Tensor& running_mean, at::Tensor& running_var, double momentum, double eps,
                           bool relu);

/// Training-mode batch norm of x [G*K, C] (statistics over all G*K rows, running statistics updated as above)
/// followed by the max over each group of K consecutive rows -> [G, C], without materialising the normalised
/// rows. Differentiable w.r.t. x, gamma and beta; the backward pass needs only x, the statistics and an int32
/// argmax (the pooled gradient is sparse, so its sums cost G rows, not G*K).
at::Tensor batch_norm_max_pool(const at::Tensor& x, const at::Tensor& gamma, const at::Tensor& beta,
                               at::Tensor& running_mean, at::Tensor& running_var, double momentum, double eps,
                               std::int64_t k);

}  // namespace sceneflow::nn::detail
