#pragma once

// Per-op kernel signatures, their device tables and the ATen-only fallbacks. Kernels and fallbacks receive
// inputs that the op file has already checked, made contiguous and found non-empty (B, N and M all > 0).

#include "kernel_table.hpp"

#include <ATen/core/Tensor.h>

#include <cstdint>
#include <tuple>
#include <utility>

namespace sceneflow::ops::detail {

// xyz [B,N,3] -> [B,M] int64.
using FarthestPointSampleKernel = at::Tensor(const at::Tensor& xyz, std::int64_t m);
KernelTable<FarthestPointSampleKernel>& farthest_point_sample_kernels();

// xyz [B,N,3], centres [B,M,3] -> (idx [B,M,nsample], count [B,M]).
using BallQueryKernel = std::tuple<at::Tensor, at::Tensor>(const at::Tensor& xyz, const at::Tensor& centres,
                                                           double radius, std::int64_t nsample);
KernelTable<BallQueryKernel>& ball_query_kernels();

// query [B,M,3], ref [B,N,3], 1 <= k -> (dist2 [B,M,k], idx [B,M,k]); the N < k fill is the kernel's job.
using KnnKernel = std::tuple<at::Tensor, at::Tensor>(const at::Tensor& query, const at::Tensor& ref, std::int64_t k);
KernelTable<KnnKernel>& knn_kernels();

// features [B,N,C], idx [B,M] -> [B,M,C]; backward: grad_out [B,M,C], idx [B,M], n -> grad_features [B,n,C].
using GatherPointsKernel = at::Tensor(const at::Tensor& features, const at::Tensor& idx);
using GatherPointsBackwardKernel = at::Tensor(const at::Tensor& grad_out, const at::Tensor& idx, std::int64_t n);
KernelTable<GatherPointsKernel>& gather_points_kernels();
KernelTable<GatherPointsBackwardKernel>& gather_points_backward_kernels();

// Weighted gather used by three_interpolate: features [B,m,C], idx [B,n,K], weight [B,n,K] (features' dtype)
// -> [B,n,C]; backward: grad_out [B,n,C], idx, weight, m -> grad_features [B,m,C].
using ThreeInterpolateKernel = at::Tensor(const at::Tensor& features, const at::Tensor& idx, const at::Tensor& weight);
using ThreeInterpolateBackwardKernel = at::Tensor(const at::Tensor& grad_out, const at::Tensor& idx,
                                                  const at::Tensor& weight, std::int64_t m);
KernelTable<ThreeInterpolateKernel>& three_interpolate_kernels();
KernelTable<ThreeInterpolateBackwardKernel>& three_interpolate_backward_kernels();

// Inverse-distance weights for three_interpolate: dist2 [B,n,K] squared distances -> [B,n,K],
// w = (1/max(sqrt(d2),1e-10)) normalised over K.
using InverseDistanceWeightsKernel = at::Tensor(const at::Tensor& dist2);
KernelTable<InverseDistanceWeightsKernel>& inverse_distance_weights_kernels();

/// ATen-only implementations (any device). Same contracts and results as the CPU kernels; slower, and the
/// neighbour searches use O(M*N) memory.
namespace aten_fallback {
at::Tensor farthest_point_sample(const at::Tensor& xyz, std::int64_t m);
std::tuple<at::Tensor, at::Tensor> ball_query(const at::Tensor& xyz, const at::Tensor& centres, double radius,
                                              std::int64_t nsample);
std::tuple<at::Tensor, at::Tensor> knn(const at::Tensor& query, const at::Tensor& ref, std::int64_t k);
at::Tensor gather_points(const at::Tensor& features, const at::Tensor& idx);
at::Tensor gather_points_backward(const at::Tensor& grad_out, const at::Tensor& idx, std::int64_t n);
at::Tensor three_interpolate(const at::Tensor& features, const at::Tensor& idx, const at::Tensor& weight);
at::Tensor three_interpolate_backward(const at::Tensor& grad_out, const at::Tensor& idx, const at::Tensor& weight,
                                      std::int64_t m);
at::Tensor inverse_distance_weights(const at::Tensor& dist2);
}  // namespace aten_fallback

/// Runs the kernel registered for the inputs' device, or the fallback.
template <class Fn, class Fallback, class... Args>
decltype(auto) dispatch(const KernelTable<Fn>& table, c10::DeviceType device, Fallback* fallback, Args&&... args) {
  if (Fn* kernel = table.find(device)) return kernel(std::forward<Args>(args)...);
  return fallback(std::forward<Args>(args)...);
}

/// Squared distances [B,M,N] between query [B,M,3] and ref [B,N,3], summed as dx*dx + dy*dy + dz*dz in that
/// order, like the CPU kernels, so that exact ties stay exact (used by the fallbacks).
at::Tensor pairwise_squared_distances(const at::Tensor& query, const at::Tensor& ref);

}  // namespace sceneflow::ops::detail
