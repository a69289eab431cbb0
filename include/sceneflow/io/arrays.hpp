#pragma once
/// Typed views of NpyArrays with shape and dtype checks whose errors name the
/// file and the array.

#include <cstdint>
#include <string>
#include <vector>

#include "sceneflow/core/point_cloud.hpp"
#include "sceneflow/io/npy.hpp"

namespace sceneflow::io {

/// `a` must be [N,3] of any numeric dtype except bool; converted to float32.
/// Throws core::FileError "<path>: array '<name>' has shape [...], expected [N,3]".
core::Points points_from_array(const NpyArray& a, const std::string& path, const std::string& name);

/// float32 [N,3] copy of `p`.
NpyArray array_from_points(const core::Points& p);

/// `a` must be 1-D of an integer or bool dtype with values in int32 range.
std::vector<std::int32_t> labels_from_array(const NpyArray& a, const std::string& path,
                                            const std::string& name);

/// int32 [N] copy of `labels`.
NpyArray array_from_labels(const std::vector<std::int32_t>& labels);

/// True when `a` is 1-D and of an integer or bool dtype.
bool is_label_array(const NpyArray& a);

/// "[3,4]"-style text of a shape, for error messages.
std::string shape_text(const std::vector<std::int64_t>& shape);

}  // namespace sceneflow::io
