#pragma once

// The two CPU knn strategies, exposed so tests can check that they agree (indices exactly, distances exactly).
// Inputs as for KnnKernel: contiguous, checked, non-empty.

#include <ATen/core/Tensor.h>

#include <cstdint>
#include <tuple>

namespace sceneflow::ops::detail {

/// The CPU knn uses the kd-tree when a cloud has at least kKnnKdTreeMinRefPoints reference points and enough
/// queries to pay for building it: kKnnKdTreeMinQueries, or kKnnKdTreeMinQueriesLargeK when k >= kKnnLargeK
/// (brute force then spends most of its time inserting into the k best). Otherwise brute force. Placed with
/// ops_bench BM_KnnBruteForce / BM_KnnKdTree (docs/ops.md): with M = N the tree is faster from N = 256 for
/// k = 1, 8 and 64; for 64 queries against 4096 points brute force wins at k = 1 and 8, the tree at k = 64.
inline constexpr std::int64_t kKnnKdTreeMinRefPoints = 256;
inline constexpr std::int64_t kKnnKdTreeMinQueries = 128;
inline constexpr std::int64_t kKnnLargeK = 32;
inline constexpr std::int64_t kKnnKdTreeMinQueriesLargeK = 32;

/// Whether knn_cpu picks the kd-tree for m queries against n reference points per cloud with k neighbours.
bool knn_cpu_uses_kd_tree(std::int64_t m, std::int64_t n, std::int64_t k);

std::tuple<at::Tensor, at::Tensor> knn_cpu_brute_force(const at::Tensor& query, const at::Tensor& ref, std::int64_t k);
std::tuple<at::Tensor, at::Tensor> knn_cpu_kd_tree(const at::Tensor& query, const at::Tensor& ref, std::int64_t k);

}  // namespace sceneflow::ops::detail
