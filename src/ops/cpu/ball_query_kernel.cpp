#include "../op_kernels.hpp"

#include <ATen/ATen.h>
#include <ATen/Parallel.h>

#include <algorithm>
#include <cstdint>
#include <vector>

namespace sceneflow::ops::detail {

namespace {

// One centre against one cloud given as structure-of-arrays x/y/z. Points are tested in chunks: a vectorised
// pass (omp simd, compiled with -fopenmp-simd) computes the inside mask of a chunk, and only chunks with a hit
// are scanned in index order, which keeps "first nsample in index order" exact.
template <class T>
void query_one(const T* x, const T* y, const T* z, std::int64_t n, const T* centre, T radius2, std::int64_t nsample,
               std::int64_t* idx, std::int64_t* count) {
  constexpr std::int64_t kChunk = 64;
  const T cx = centre[0];
  const T cy = centre[1];
  const T cz = centre[2];
  std::uint8_t inside[kChunk];
  std::int64_t found = 0;
  for (std::int64_t start = 0; start < n && found < nsample; start += kChunk) {
    const std::int64_t size = std::min(kChunk, n - start);
    int any = 0;
#pragma omp simd reduction(| : any)
    for (std::int64_t j = 0; j < size; ++j) {
      const T dx = cx - x[start + j];
      const T dy = cy - y[start + j];
      const T dz = cz - z[start + j];
      const int hit = dx * dx + dy * dy + dz * dz < radius2;
      inside[j] = static_cast<std::uint8_t>(hit);
      any |= hit;
    }
    if (!any) continue;
    for (std::int64_t j = 0; j < size && found < nsample; ++j) {
      if (inside[j]) idx[found++] = start + j;
    }
  }
  // The original fill rule: unused slots repeat the first neighbour, or index 0 when there is none.
  std::fill(idx + found, idx + nsample, found > 0 ? idx[0] : std::int64_t{0});
  *count = found;
}

std::tuple<at::Tensor, at::Tensor> ball_query_cpu(const at::Tensor& xyz, const at::Tensor& centres, double radius,
                                                  std::int64_t nsample) {
  const auto batch = xyz.size(0);
  const auto n = xyz.size(1);
  const auto m = centres.size(1);
  auto idx = at::empty({batch, m, nsample}, xyz.options().dtype(at::kLong));
  auto count = at::empty({batch, m}, xyz.options().dtype(at::kLong));
  auto* idx_ptr = idx.data_ptr<std::int64_t>();
  auto* count_ptr = count.data_ptr<std::int64_t>();
  AT_DISPATCH_FLOATING_TYPES(xyz.scalar_type(), "ball_query_cpu", [&] {
    const auto* points = xyz.data_ptr<scalar_t>();
    const auto* queries = centres.data_ptr<scalar_t>();
    const auto radius2 = static_cast<scalar_t>(radius * radius);
    std::vector<scalar_t> soa(static_cast<std::size_t>(batch * n * 3));
    for (std::int64_t b = 0; b < batch; ++b) {
      for (std::int64_t i = 0; i < n; ++i) {
        for (int c = 0; c < 3; ++c) soa[(b * 3 + c) * n + i] = points[(b * n + i) * 3 + c];
      }
    }
    // Each centre scans up to N points; aim for ~64k distance evaluations per task.
    const std::int64_t grain = std::max<std::int64_t>(1, 65536 / n);
    at::parallel_for(0, batch * m, grain, [&](std::int64_t begin, std::int64_t end) {
      for (std::int64_t q = begin; q < end; ++q) {
        const auto* cloud = soa.data() + (q / m) * 3 * n;
        query_one(cloud, cloud + n, cloud + 2 * n, n, queries + q * 3, radius2, nsample, idx_ptr + q * nsample,
                  count_ptr + q);
      }
    });
  });
  return {idx, count};
}

const KernelRegistrar<BallQueryKernel> kRegistrar(ball_query_kernels(), c10::DeviceType::CPU, &ball_query_cpu);

}  // namespace

}  // namespace sceneflow::ops::detail
