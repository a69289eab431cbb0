#include "../op_kernels.hpp"

#include <ATen/ATen.h>
#include <ATen/Parallel.h>

#include <algorithm>
#include <cstring>

namespace sceneflow::ops::detail {

namespace {

at::Tensor gather_points_cpu(const at::Tensor& features, const at::Tensor& idx) {
  const auto batch = features.size(0);
  const auto n = features.size(1);
  const auto channels = features.size(2);
  const auto m = idx.size(1);
  auto out = at::empty({batch, m, channels}, features.options());
  const auto* index = idx.data_ptr<std::int64_t>();
  AT_DISPATCH_FLOATING_TYPES(features.scalar_type(), "gather_points_cpu", [&] {
    const auto* src = features.data_ptr<scalar_t>();
    auto* dst = out.data_ptr<scalar_t>();
    const auto row_bytes = static_cast<std::size_t>(channels) * sizeof(scalar_t);
    at::parallel_for(0, batch * m, std::max<std::int64_t>(1, 16384 / std::max<std::int64_t>(1, channels)),
                     [&](std::int64_t begin, std::int64_t end) {
                       for (std::int64_t r = begin; r < end; ++r) {
                         const auto b = r / m;
                         std::memcpy(dst + r * channels, src + (b * n + index[r]) * channels, row_bytes);
                       }
                     });
  });
  return out;
}

// Scatter-add of rows: several rows may hit the same point (duplicate indices accumulate), so threads split the
// work by (batch, channel block) and each thread owns the columns it writes; no atomics needed.
at::Tensor gather_points_backward_cpu(const at::Tensor& grad_out, const at::Tensor& idx, std::int64_t n) {
  const auto batch = grad_out.size(0);
  const auto m = grad_out.size(1);
  const auto channels = grad_out.size(2);
  auto grad_features = at::zeros({batch, n, channels}, grad_out.options());
  const auto* index = idx.data_ptr<std::int64_t>();
  constexpr std::int64_t kBlock = 16;
  const auto blocks = (channels + kBlock - 1) / kBlock;
  AT_DISPATCH_FLOATING_TYPES(grad_out.scalar_type(), "gather_points_backward_cpu", [&] {
    const auto* grad = grad_out.data_ptr<scalar_t>();
    auto* acc = grad_features.data_ptr<scalar_t>();
    at::parallel_for(0, batch * blocks, 1, [&](std::int64_t begin, std::int64_t end) {
      for (std::int64_t task = begin; task < end; ++task) {
        const auto b = task / blocks;
        const auto c0 = (task % blocks) * kBlock;
        const auto c1 = std::min(channels, c0 + kBlock);
        for (std::int64_t r = 0; r < m; ++r) {
          const auto* g = grad + (b * m + r) * channels;
          auto* a = acc + (b * n + index[b * m + r]) * channels;
          for (std::int64_t c = c0; c < c1; ++c) a[c] += g[c];
        }
      }
    });
  });
  return grad_features;
}

const KernelRegistrar<GatherPointsKernel> kForward(gather_points_kernels(), c10::DeviceType::CPU, &gather_points_cpu);
const KernelRegistrar<GatherPointsBackwardKernel> kBackward(gather_points_backward_kernels(), c10::DeviceType::CPU,
                                                            &gather_points_backward_cpu);

}  // namespace

}  // namespace sceneflow::ops::detail
