#include "fused_grouped_mlp.hpp"

#include <ATen/ATen.h>
#include <ATen/Dispatch.h>
#include <ATen/Parallel.h>

#include <algorithm>
#include <vector>

#include "point_linear.hpp"

namespace sceneflow::nn::detail {
namespace {

// Rows of per-neighbour activations per task: 4096 x 128 float32 = 2 MiB, about one core's L2.
constexpr std::int64_t kRowsPerChunk = 4096;

template <typename T>
void gather_add_relu_rows(const T* __restrict__ src, const T* __restrict__ centre, T* __restrict__ dst,
                          std::int64_t c) {
  for (std::int64_t ch = 0; ch < c; ++ch) dst[ch] = std::max(src[ch] + centre[ch], T(0));
}

template <typename T>
void max_rows(const T* __restrict__ row, T* __restrict__ best, std::int64_t c) {
  for (std::int64_t ch = 0; ch < c; ++ch) best[ch] = std::max(best[ch], row[ch]);
}

}  // namespace

bool can_fuse_grouped_mlp(const SharedMlpImpl& mlp, const at::Tensor& like) {
  return !mlp.is_training() && !at::GradMode::is_enabled() && like.device().is_cpu() && mlp.options().relu();
}

at::Tensor fused_grouped_mlp(const SharedMlpImpl& mlp, const at::Tensor& per_neighbour,
                             const at::Tensor& per_centre, const at::Tensor& idx) {
  TORCH_CHECK(!mlp.is_training(), "fused_grouped_mlp: inference only");
  const at::Tensor p = per_neighbour.contiguous(), q = per_centre.contiguous(), index = idx.contiguous();
  const std::int64_t batch = index.size(0), m = index.size(1), k = index.size(2), n = p.size(1);
  const std::int64_t c0 = p.size(2);
  std::vector<std::pair<at::Tensor, at::Tensor>> layers;
  for (std::size_t i = 1; i < mlp.num_layers(); ++i) {
    auto [w, b] = mlp.layer_map(i);
    layers.emplace_back(w.contiguous(), b.contiguous());
  }
  const std::int64_t c_last = layers.empty() ? c0 : layers.back().first.size(0);
  at::Tensor out = at::empty({batch, m, c_last}, p.options());
  const std::int64_t centres = batch * m;
  // At least one chunk per thread where there are enough centres (small batches, coarse levels).
  const std::int64_t threads = std::max<std::int64_t>(1, at::get_num_threads());
  const std::int64_t per_chunk = std::max<std::int64_t>(
      1, std::min(kRowsPerChunk / std::max<std::int64_t>(1, k), (centres + threads - 1) / threads));
  const std::int64_t chunks = (centres + per_chunk - 1) / per_chunk;
  AT_DISPATCH_FLOATING_TYPES(p.scalar_type(), "fused_grouped_mlp", [&] {
    const scalar_t* pp = p.data_ptr<scalar_t>();
    const scalar_t* pq = q.data_ptr<scalar_t>();
    const std::int64_t* pi = index.data_ptr<std::int64_t>();
    scalar_t* po = out.data_ptr<scalar_t>();
    // Inside the region every op (oneDNN included) runs single-threaded on its own chunk.
    at::parallel_for(0, chunks, 1, [&](std::int64_t begin, std::int64_t end) {
      for (std::int64_t chunk = begin; chunk < end; ++chunk) {
        const std::int64_t first = chunk * per_chunk, last = std::min(centres, first + per_chunk);
        const std::int64_t rows = (last - first) * k;
        at::Tensor z = at::empty({rows, c0}, p.options());
        scalar_t* pz = z.data_ptr<scalar_t>();
        for (std::int64_t bm = first; bm < last; ++bm) {
          const std::int64_t b = bm / m;
          for (std::int64_t j = 0; j < k; ++j) {
            gather_add_relu_rows(pp + (b * n + pi[bm * k + j]) * c0, pq + bm * c0,
                                 pz + ((bm - first) * k + j) * c0, c0);
          }
        }
        at::Tensor h = z;
        for (std::size_t i = 0; i < layers.size(); ++i) {
          h = point_linear(h, layers[i].first, layers[i].second);
          // The last ReLU is applied after pooling (ReLU commutes with max).
          if (i + 1 < layers.size()) at::relu_(h);
        }
        const scalar_t* ph = h.data_ptr<scalar_t>();
        for (std::int64_t bm = first; bm < last; ++bm) {
          scalar_t* best = po + bm * c_last;
          const scalar_t* rows_of_centre = ph + (bm - first) * k * c_last;
          std::copy(rows_of_centre, rows_of_centre + c_last, best);
          for (std::int64_t j = 1; j < k; ++j) max_rows(rows_of_centre + j * c_last, best, c_last);
          for (std::int64_t ch = 0; ch < c_last; ++ch) best[ch] = std::max(best[ch], scalar_t(0));
        }
      }
    });
  });
  return out;
}

}  // namespace sceneflow::nn::detail
