#pragma once
/// A fixed-seed random subset of a cloud's rows, for registering and scoring large clouds on fewer points. Random
/// rather than strided: a sweep's rows follow its scan pattern (ring by ring, or column by column of 64 beams), and
/// every k-th row can be one ring, one face or one beam.

#include <cstdint>
#include <vector>

#include "sceneflow/core/point_cloud.hpp"

namespace sceneflow::registration {

/// `max` of the row indices 0 … n−1, drawn without replacement from `seed`, in increasing order; all of them where
/// n ≤ max or max ≤ 0.
std::vector<std::int64_t> subsample_rows(std::int64_t n, std::int64_t max, std::uint64_t seed = 0);

/// The rows of `points` [N,3] that subsample_rows picks.
core::Points subsample(const core::Points& points, std::int64_t max, std::uint64_t seed = 0);

}  // namespace sceneflow::registration
