#pragma once
/// PLY point clouds (ascii and binary_little_endian).

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "sceneflow/core/point_cloud.hpp"
#include "sceneflow/io/read_options.hpp"

namespace sceneflow::io {

/// Reads the "vertex" element: x, y, z plus every other scalar property
/// (float/double/(u)char/(u)short/(u)int, also spelled int8..float64) as a
/// float field. List properties and other elements are skipped.
core::PointCloud read_ply(const std::string& path, const ReadOptions& o = {});

/// Parses the bytes of a whole PLY file; `name` names it in errors.
core::PointCloud parse_ply(const std::uint8_t* data, std::size_t size, const std::string& name,
                           const ReadOptions& o = {});

enum class PlyFormat { kAscii, kBinaryLittleEndian };

/// Writes x, y, z and every field as float properties, except fields named
/// "red", "green", "blue", written as uchar (values rounded and clamped to
/// 0..255), so clouds with colour and e.g. "flow_x" open in common viewers.
void write_ply(const std::string& path, const core::PointCloud& c,
               PlyFormat f = PlyFormat::kBinaryLittleEndian);

/// The bytes write_ply writes.
std::vector<std::uint8_t> serialize_ply(const core::PointCloud& c, PlyFormat f = PlyFormat::kBinaryLittleEndian);

}  // namespace sceneflow::io
