#pragma once

#include <ATen/core/Tensor.h>

#include <cstdint>
#include <tuple>

namespace sceneflow::ops {

/// k nearest neighbours of each query point among the reference points.
/// query: [B,M,3] float32/float64; ref: [B,N,3] same dtype and device; k >= 1.
/// Returns (dist2 [B,M,k] same dtype as query, squared Euclidean, ascending, no grad; idx [B,M,k] int64).
/// Ties go to the lower reference index. N < k (N >= 1): the missing slots repeat the farthest neighbour found
/// (last valid distance and index). Empty input returns early: B == 0 or M == 0 -> [B,M,k]; N == 0 -> [B,M,0]
/// (no neighbour exists, so the neighbour dimension is empty).
/// On CPU a brute-force kernel is used for small N and a kd-tree (nanoflann) for large N; both give the same
/// result.
std::tuple<at::Tensor, at::Tensor> knn(const at::Tensor& query, const at::Tensor& ref, std::int64_t k);

}  // namespace sceneflow::ops
