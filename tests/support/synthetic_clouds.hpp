#pragma once

// Fixed-seed point clouds for the op tests, built with std::mt19937 so they do not depend on torch's generator.

#include <ATen/ATen.h>

#include <cstdint>
#include <random>

namespace sceneflow::test {

/// [b,n,3] points uniform in [0,sx]x[0,sy]x[0,sz], shifted by `offset` on every axis.
inline at::Tensor uniform_cloud(std::int64_t b, std::int64_t n, std::uint32_t seed, at::ScalarType dtype,
                                double sx = 30.0, double sy = 30.0, double sz = 3.0, double offset = 0.0) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> ux(0.0, sx), uy(0.0, sy), uz(0.0, sz);
  auto out = at::empty({b, n, 3}, at::kDouble);
  auto a = out.accessor<double, 3>();
  for (std::int64_t i = 0; i < b; ++i) {
    for (std::int64_t j = 0; j < n; ++j) {
      a[i][j][0] = ux(rng) + offset;
      a[i][j][1] = uy(rng) + offset;
      a[i][j][2] = uz(rng) + offset;
    }
  }
  return out.to(dtype);
}

/// [b,n,3] points on the integer grid {0..side-1}^3 (random picks, so duplicates occur): squared distances are
/// small integers, exact in float32, so equal distances compare equal and tie rules can be checked exactly.
inline at::Tensor grid_cloud(std::int64_t b, std::int64_t n, std::int64_t side, std::uint32_t seed,
                             at::ScalarType dtype) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<std::int64_t> pick(0, side - 1);
  auto out = at::empty({b, n, 3}, at::kDouble);
  auto a = out.accessor<double, 3>();
  for (std::int64_t i = 0; i < b; ++i) {
    for (std::int64_t j = 0; j < n; ++j) {
      for (int c = 0; c < 3; ++c) a[i][j][c] = static_cast<double>(pick(rng));
    }
  }
  return out.to(dtype);
}

/// [b,n,c] features uniform in [-1,1].
inline at::Tensor uniform_features(std::int64_t b, std::int64_t n, std::int64_t c, std::uint32_t seed,
                                   at::ScalarType dtype) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto out = at::empty({b, n, c}, at::kDouble);
  auto* p = out.data_ptr<double>();
  for (std::int64_t i = 0; i < out.numel(); ++i) p[i] = u(rng);
  return out.to(dtype);
}

/// [b,m,...] int64 indices uniform in [0,n) with the given trailing shape.
inline at::Tensor random_indices(at::IntArrayRef shape, std::int64_t n, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<std::int64_t> pick(0, n - 1);
  auto out = at::empty(shape, at::kLong);
  auto* p = out.data_ptr<std::int64_t>();
  for (std::int64_t i = 0; i < out.numel(); ++i) p[i] = pick(rng);
  return out;
}

/// The same values as `t` in a non-contiguous layout (a transposed copy viewed back).
inline at::Tensor non_contiguous(const at::Tensor& t) {
  const auto last = t.dim() - 1;
  auto strided = t.transpose(0, last).contiguous().transpose(0, last);
  return strided;
}

}  // namespace sceneflow::test
