#pragma once

/// Umbrella header for the point operators used by FlowNet3D (sampling, grouping, neighbour search,
/// interpolation). All ops take channels-last batched tensors ([B,N,3] coordinates, [B,N,C] features,
/// int64 indices) and check their inputs with TORCH_CHECK (c10::Error) naming the argument. See docs/ops.md.

#include "sceneflow/ops/ball_query.hpp"
#include "sceneflow/ops/farthest_point_sample.hpp"
#include "sceneflow/ops/gather_points.hpp"
#include "sceneflow/ops/group_points.hpp"
#include "sceneflow/ops/knn.hpp"
#include "sceneflow/ops/three_interpolate.hpp"
