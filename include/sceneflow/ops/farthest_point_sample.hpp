#pragma once

#include <ATen/core/Tensor.h>

#include <cstdint>

namespace sceneflow::ops {

/// Farthest point sampling (PointNet++ / FlowNet3D sampling layer).
/// xyz: [B,N,3] float32 or float64, any device, any strides.
/// Returns [B,M] int64 indices into N, on xyz's device. The first pick is index 0 (as the original op); each
/// next pick maximises the squared distance to the already chosen set; ties go to the lowest index.
/// m > N: after all N points are chosen the remaining M-N slots are filled with index 0.
/// Empty input returns early: B == 0 -> [0,M]; M == 0 -> [B,0]; N == 0 -> [B,0] (there is nothing to pick).
/// m < 0 is an error. No gradient (indices).
at::Tensor farthest_point_sample(const at::Tensor& xyz, std::int64_t m);

}  // namespace sceneflow::ops
