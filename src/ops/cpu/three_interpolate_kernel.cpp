#include "../op_kernels.hpp"

#include <ATen/ATen.h>
#include <ATen/Parallel.h>

#include <algorithm>
#include <cmath>

namespace sceneflow::ops::detail {

namespace {

// out[b,i,:] = sum_j weight[b,i,j] * features[b, idx[b,i,j], :], j over the K (<= 3) nearest sources.
at::Tensor three_interpolate_cpu(const at::Tensor& features, const at::Tensor& idx, const at::Tensor& weight) {
  const auto batch = features.size(0);
  const auto m = features.size(1);
  const auto channels = features.size(2);
  const auto n = idx.size(1);
  const auto k = idx.size(2);
  auto out = at::empty({batch, n, channels}, features.options());
  const auto* index = idx.data_ptr<std::int64_t>();
  AT_DISPATCH_FLOATING_TYPES(features.scalar_type(), "three_interpolate_cpu", [&] {
    const auto* src = features.data_ptr<scalar_t>();
    const auto* w = weight.data_ptr<scalar_t>();
    auto* dst = out.data_ptr<scalar_t>();
    at::parallel_for(0, batch * n, std::max<std::int64_t>(1, 8192 / std::max<std::int64_t>(1, channels * k)),
                     [&](std::int64_t begin, std::int64_t end) {
                       for (std::int64_t t = begin; t < end; ++t) {
                         const auto b = t / n;
                         scalar_t* __restrict__ o = dst + t * channels;
                         std::fill(o, o + channels, scalar_t(0));
                         for (std::int64_t j = 0; j < k; ++j) {
                           const scalar_t wj = w[t * k + j];
                           const scalar_t* __restrict__ f = src + (b * m + index[t * k + j]) * channels;
                           for (std::int64_t c = 0; c < channels; ++c) o[c] += wj * f[c];
                         }
                       }
                     });
  });
  return out;
}

// Weighted scatter-add; threads own (batch, channel block) columns as in the gather backward.
at::Tensor three_interpolate_backward_cpu(const at::Tensor& grad_out, const at::Tensor& idx, const at::Tensor& weight,
                                          std::int64_t m) {
  const auto batch = grad_out.size(0);
  const auto n = grad_out.size(1);
  const auto channels = grad_out.size(2);
  const auto k = idx.size(2);
  auto grad_features = at::zeros({batch, m, channels}, grad_out.options());
  const auto* index = idx.data_ptr<std::int64_t>();
  constexpr std::int64_t kBlock = 16;
  const auto blocks = (channels + kBlock - 1) / kBlock;
  AT_DISPATCH_FLOATING_TYPES(grad_out.scalar_type(), "three_interpolate_backward_cpu", [&] {
    const auto* grad = grad_out.data_ptr<scalar_t>();
    const auto* w = weight.data_ptr<scalar_t>();
    auto* acc = grad_features.data_ptr<scalar_t>();
    at::parallel_for(0, batch * blocks, 1, [&](std::int64_t begin, std::int64_t end) {
      for (std::int64_t task = begin; task < end; ++task) {
        const auto b = task / blocks;
        const auto c0 = (task % blocks) * kBlock;
        const auto c1 = std::min(channels, c0 + kBlock);
        for (std::int64_t i = 0; i < n; ++i) {
          const auto t = b * n + i;
          const auto* g = grad + t * channels;
          for (std::int64_t j = 0; j < k; ++j) {
            const scalar_t wj = w[t * k + j];
            auto* a = acc + (b * m + index[t * k + j]) * channels;
            for (std::int64_t c = c0; c < c1; ++c) a[c] += wj * g[c];
          }
        }
      }
    });
  });
  return grad_features;
}

// w_j = (1/max(d_j,1e-10)) / sum_l (1/max(d_l,1e-10)), d = sqrt(dist2): Euclidean, clamped as the original.
at::Tensor inverse_distance_weights_cpu(const at::Tensor& dist2) {
  const auto rows = dist2.numel() / dist2.size(-1);
  const auto k = dist2.size(-1);
  auto weight = at::empty_like(dist2);
  AT_DISPATCH_FLOATING_TYPES(dist2.scalar_type(), "inverse_distance_weights_cpu", [&] {
    const auto* d = dist2.data_ptr<scalar_t>();
    auto* w = weight.data_ptr<scalar_t>();
    at::parallel_for(0, rows, 4096, [&](std::int64_t begin, std::int64_t end) {
      for (std::int64_t r = begin; r < end; ++r) {
        scalar_t total = 0;
        for (std::int64_t j = 0; j < k; ++j) {
          const scalar_t inverse = scalar_t(1) / std::max(std::sqrt(d[r * k + j]), scalar_t(1e-10));
          w[r * k + j] = inverse;
          total += inverse;
        }
        for (std::int64_t j = 0; j < k; ++j) w[r * k + j] /= total;
      }
    });
  });
  return weight;
}

const KernelRegistrar<InverseDistanceWeightsKernel> kWeights(inverse_distance_weights_kernels(), c10::DeviceType::CPU,
                                                             &inverse_distance_weights_cpu);
const KernelRegistrar<ThreeInterpolateKernel> kForward(three_interpolate_kernels(), c10::DeviceType::CPU,
                                                       &three_interpolate_cpu);
const KernelRegistrar<ThreeInterpolateBackwardKernel> kBackward(three_interpolate_backward_kernels(),
                                                                c10::DeviceType::CPU, &three_interpolate_backward_cpu);

}  // namespace

}  // namespace sceneflow::ops::detail
