#pragma once

// Naive reference implementations of the point ops: plain loops over std::vector, written from the contracts in
// docs/ops.md and independently of src/ops. Inputs are CPU tensors of dtype T; distances are computed in T with
// the same formula (dx*dx + dy*dy + dz*dz) so that exact ties are exact here too.

#include <ATen/ATen.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <tuple>
#include <utility>
#include <vector>

namespace sceneflow::test {

template <class T>
std::vector<T> to_vector(const at::Tensor& t) {
  const auto c = t.contiguous();
  const T* p = c.data_ptr<T>();
  return std::vector<T>(p, p + c.numel());
}

template <class T>
at::Tensor from_vector(const std::vector<T>& v, at::IntArrayRef shape) {
  at::Tensor out = at::empty(shape, at::TensorOptions().dtype(c10::CppTypeToScalarType<T>::value));
  std::copy(v.begin(), v.end(), out.data_ptr<T>());
  return out;
}

template <class T>
T squared_distance(const T* a, const T* b) {
  const T dx = a[0] - b[0];
  const T dy = a[1] - b[1];
  const T dz = a[2] - b[2];
  return dx * dx + dy * dy + dz * dz;
}

/// Farthest point sampling from index 0, argmax with lowest index on ties.
template <class T>
at::Tensor reference_fps(const at::Tensor& xyz, std::int64_t m) {
  const auto b_size = xyz.size(0);
  const auto n = xyz.size(1);
  const auto p = to_vector<T>(xyz);
  std::vector<std::int64_t> out;
  for (std::int64_t b = 0; b < b_size; ++b) {
    const T* pts = p.data() + b * n * 3;
    std::vector<T> nearest(n, std::numeric_limits<T>::infinity());
    std::int64_t current = 0;
    for (std::int64_t s = 0; s < m; ++s) {
      out.push_back(current);
      std::int64_t best = 0;
      T best_d = -1;
      for (std::int64_t i = 0; i < n; ++i) {
        nearest[i] = std::min(nearest[i], squared_distance(pts + 3 * i, pts + 3 * current));
        if (nearest[i] > best_d) {
          best_d = nearest[i];
          best = i;
        }
      }
      current = best;
    }
  }
  return from_vector(out, {b_size, m});
}

/// Ball query: first nsample points in index order with d2 < r^2; fill with the first, or 0 when none.
template <class T>
std::tuple<at::Tensor, at::Tensor> reference_ball_query(const at::Tensor& xyz, const at::Tensor& centres, double radius,
                                                        std::int64_t nsample) {
  const auto b_size = xyz.size(0);
  const auto n = xyz.size(1);
  const auto m = centres.size(1);
  const auto p = to_vector<T>(xyz);
  const auto c = to_vector<T>(centres);
  const T r2 = static_cast<T>(radius * radius);
  std::vector<std::int64_t> idx;
  std::vector<std::int64_t> count;
  for (std::int64_t b = 0; b < b_size; ++b) {
    for (std::int64_t j = 0; j < m; ++j) {
      std::vector<std::int64_t> found;
      for (std::int64_t i = 0; i < n; ++i) {
        if (squared_distance(c.data() + (b * m + j) * 3, p.data() + (b * n + i) * 3) < r2) found.push_back(i);
      }
      count.push_back(std::min<std::int64_t>(nsample, static_cast<std::int64_t>(found.size())));
      for (std::int64_t s = 0; s < nsample; ++s) {
        if (s < static_cast<std::int64_t>(found.size())) {
          idx.push_back(found[s]);
        } else {
          idx.push_back(found.empty() ? 0 : found[0]);
        }
      }
    }
  }
  return {from_vector(idx, {b_size, m, nsample}), from_vector(count, {b_size, m})};
}

/// k nearest neighbours by sorting every (d2, index) pair; N < k repeats the last one.
template <class T>
std::tuple<at::Tensor, at::Tensor> reference_knn(const at::Tensor& query, const at::Tensor& ref, std::int64_t k) {
  const auto b_size = query.size(0);
  const auto m = query.size(1);
  const auto n = ref.size(1);
  const auto q = to_vector<T>(query);
  const auto r = to_vector<T>(ref);
  std::vector<T> dist;
  std::vector<std::int64_t> idx;
  for (std::int64_t b = 0; b < b_size; ++b) {
    for (std::int64_t j = 0; j < m; ++j) {
      std::vector<std::pair<T, std::int64_t>> all;
      for (std::int64_t i = 0; i < n; ++i) {
        all.emplace_back(squared_distance(q.data() + (b * m + j) * 3, r.data() + (b * n + i) * 3), i);
      }
      std::sort(all.begin(), all.end());
      for (std::int64_t s = 0; s < k; ++s) {
        const auto& pick = all[std::min<std::int64_t>(s, n - 1)];
        dist.push_back(pick.first);
        idx.push_back(pick.second);
      }
    }
  }
  return {from_vector(dist, {b_size, m, k}), from_vector(idx, {b_size, m, k})};
}

/// Rows of features [B,N,C] picked by idx [B,...] (any trailing index shape) -> [B,...,C].
template <class T>
at::Tensor reference_gather(const at::Tensor& features, const at::Tensor& idx) {
  const auto b_size = features.size(0);
  const auto n = features.size(1);
  const auto c = features.size(2);
  const auto f = to_vector<T>(features);
  const auto ix = to_vector<std::int64_t>(idx);
  const auto per_batch = b_size == 0 ? 0 : static_cast<std::int64_t>(ix.size()) / b_size;
  std::vector<T> out;
  for (std::int64_t b = 0; b < b_size; ++b) {
    for (std::int64_t j = 0; j < per_batch; ++j) {
      const auto row = ix[b * per_batch + j];
      for (std::int64_t ch = 0; ch < c; ++ch) out.push_back(f[(b * n + row) * c + ch]);
    }
  }
  auto shape = idx.sizes().vec();
  shape.push_back(c);
  return from_vector(out, shape);
}

/// Inverse-distance interpolation over the min(3, m) nearest sources (Euclidean distance, clamped at 1e-10).
template <class T>
at::Tensor reference_three_interpolate(const at::Tensor& targets, const at::Tensor& sources,
                                       const at::Tensor& features) {
  const auto b_size = targets.size(0);
  const auto n = targets.size(1);
  const auto m = sources.size(1);
  const auto c = features.size(2);
  const auto k = std::min<std::int64_t>(3, m);
  const auto [dist, idx] = reference_knn<T>(targets, sources, k);
  const auto d = to_vector<T>(dist);
  const auto ix = to_vector<std::int64_t>(idx);
  const auto f = to_vector<T>(features);
  std::vector<T> out(static_cast<std::size_t>(b_size * n * c), T(0));
  for (std::int64_t b = 0; b < b_size; ++b) {
    for (std::int64_t i = 0; i < n; ++i) {
      double inverse[3];
      double total = 0;
      for (std::int64_t j = 0; j < k; ++j) {
        inverse[j] = 1.0 / std::max(std::sqrt(static_cast<double>(d[(b * n + i) * k + j])), 1e-10);
        total += inverse[j];
      }
      for (std::int64_t j = 0; j < k; ++j) {
        const auto row = ix[(b * n + i) * k + j];
        for (std::int64_t ch = 0; ch < c; ++ch) {
          out[(b * n + i) * c + ch] += static_cast<T>(inverse[j] / total * f[(b * m + row) * c + ch]);
        }
      }
    }
  }
  return from_vector(out, {b_size, n, c});
}

}  // namespace sceneflow::test
