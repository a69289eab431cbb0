#pragma once

#include <ATen/core/Tensor.h>

#include <cstdint>
#include <tuple>

namespace sceneflow::ops {

/// Ball query (PointNet++ grouping).
/// xyz: [B,N,3] float32/float64; centres: [B,M,3] same dtype and device; radius > 0; nsample >= 1.
/// Returns (idx [B,M,nsample] int64, count [B,M] int64). idx holds the first nsample points in index order with
/// squared distance < radius^2 (strict); the remaining slots repeat the first found index; a centre with no
/// neighbour gets index 0 in all slots and count 0. count is the number found (<= nsample).
/// Empty input returns early: B == 0 or M == 0 -> idx [B,M,nsample]; N == 0 -> idx [B,M,0] (index 0 would not
/// exist) and count all 0.
std::tuple<at::Tensor, at::Tensor> ball_query(const at::Tensor& xyz, const at::Tensor& centres, double radius,
                                              std::int64_t nsample);

}  // namespace sceneflow::ops
