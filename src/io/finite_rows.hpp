#pragma once
// Non-finite coordinate handling shared by the cloud readers.

#include <cstdint>
#include <string>
#include <vector>

#include "sceneflow/core/point_cloud.hpp"
#include "sceneflow/io/read_options.hpp"

namespace sceneflow::io::detail {

/// Index of the first row of `points` with a NaN/Inf entry, or -1.
std::int64_t first_non_finite_row(const core::Points& points);

/// Sets keep[i] = 0 for every row i of `points` with a NaN/Inf entry.
void clear_non_finite(const core::Points& points, std::vector<std::uint8_t>& keep);

/// The indices i with keep[i] != 0.
std::vector<std::int64_t> kept_indices(const std::vector<std::uint8_t>& keep);

/// "point 17 of <what> has a non-finite value (nan, 1, 2); ..." as a FileError.
[[noreturn]] void throw_non_finite(const std::string& path, const std::string& what, const core::Points& points,
                                   std::int64_t row);

/// Applies `options` to a single cloud: throws on a non-finite coordinate or
/// drops those points, then throws if no point is left. `what` names the
/// source in messages ("array 'points'", "the vertex element", ...).
core::PointCloud finish_cloud(core::PointCloud cloud, const std::string& path, const std::string& what,
                              const ReadOptions& options);

}  // namespace sceneflow::io::detail
