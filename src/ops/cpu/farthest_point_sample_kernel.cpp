#include "../op_kernels.hpp"

#include <ATen/ATen.h>
#include <ATen/Parallel.h>

#include <algorithm>
#include <cstdint>
#include <limits>
#include <vector>

namespace sceneflow::ops::detail {

namespace {

// First i with values[i] == target (which exists): a vectorised "any equal" test per chunk, then a short scan.
template <class T>
std::int64_t first_index_of(const T* values, std::int64_t n, T target) {
  constexpr std::int64_t kChunk = 64;
  std::int64_t i = 0;
  for (; i + kChunk <= n; i += kChunk) {
    int hit = 0;
#pragma omp simd reduction(| : hit)
    for (std::int64_t j = i; j < i + kChunk; ++j) hit |= static_cast<int>(values[j] == target);
    if (hit) break;
  }
  while (values[i] != target) ++i;
  return i;
}

// One batch item: points in structure-of-arrays form so that the distance update is a plain loop over
// contiguous x/y/z arrays. The loop also tracks the largest minimum distance; `omp simd reduction(max)`
// (compiled with -fopenmp-simd, no OpenMP runtime) lets the compiler vectorise that reduction, which it
// otherwise refuses because of NaN semantics (inputs are checked finite). The pick is then the first index that
// holds the maximum, so ties go to the lowest index.
template <class T>
void sample_one(const T* xyz, std::int64_t n, std::int64_t m, std::int64_t* out) {
  // max() rather than infinity as the start value keeps everything finite (squared distances of checked
  // coordinates are far below it).
  std::vector<T> x(n), y(n), z(n), min_dist2(n, std::numeric_limits<T>::max());
  for (std::int64_t i = 0; i < n; ++i) {
    x[i] = xyz[3 * i];
    y[i] = xyz[3 * i + 1];
    z[i] = xyz[3 * i + 2];
  }
  T* __restrict__ px = x.data();
  T* __restrict__ py = y.data();
  T* __restrict__ pz = z.data();
  T* __restrict__ pd = min_dist2.data();
  std::int64_t farthest = 0;  // the original op starts at index 0
  for (std::int64_t s = 0; s < m; ++s) {
    out[s] = farthest;
    const T cx = px[farthest];
    const T cy = py[farthest];
    const T cz = pz[farthest];
    T best = 0;
    // Written with plain conditionals on values: std::min/std::max return references, which keeps GCC from
    // if-converting (and so vectorising) the loop.
#pragma omp simd reduction(max : best)
    for (std::int64_t i = 0; i < n; ++i) {
      const T dx = px[i] - cx;
      const T dy = py[i] - cy;
      const T dz = pz[i] - cz;
      const T d2 = dx * dx + dy * dy + dz * dz;
      const T d = d2 < pd[i] ? d2 : pd[i];
      pd[i] = d;
      best = best < d ? d : best;
    }
    if (best == T(0)) {
      // Every point is at distance 0 from the chosen set (all chosen, or only duplicates left): the argmax rule
      // would pick index 0 from now on, so fill the rest directly.
      std::fill(out + s + 1, out + m, std::int64_t{0});
      return;
    }
    farthest = first_index_of(pd, n, best);
  }
}

at::Tensor farthest_point_sample_cpu(const at::Tensor& xyz, std::int64_t m) {
  const auto batch = xyz.size(0);
  const auto n = xyz.size(1);
  auto out = at::empty({batch, m}, xyz.options().dtype(at::kLong));
  auto* out_ptr = out.data_ptr<std::int64_t>();
  AT_DISPATCH_FLOATING_TYPES(xyz.scalar_type(), "farthest_point_sample_cpu", [&] {
    const auto* points = xyz.data_ptr<scalar_t>();
    // The picks within one cloud are sequential, so parallelise over the batch.
    at::parallel_for(0, batch, 1, [&](std::int64_t begin, std::int64_t end) {
      for (std::int64_t b = begin; b < end; ++b) sample_one(points + b * n * 3, n, m, out_ptr + b * m);
    });
  });
  return out;
}

const KernelRegistrar<FarthestPointSampleKernel> kRegistrar(farthest_point_sample_kernels(), c10::DeviceType::CPU,
                                                            &farthest_point_sample_cpu);

}  // namespace

}  // namespace sceneflow::ops::detail
