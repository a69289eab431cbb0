#pragma once
/// PCL .pcd point clouds (DATA ascii and binary; binary_compressed is refused).

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "sceneflow/core/point_cloud.hpp"
#include "sceneflow/io/read_options.hpp"

namespace sceneflow::io {

/// Reads x, y, z and every other field as float fields. A field with COUNT k > 1
/// becomes fields "<name>_0".."<name>_<k-1>"; a packed 4-byte "rgb"/"rgba"
/// field becomes fields "red", "green", "blue" (0..255); "_" padding is skipped.
core::PointCloud read_pcd(const std::string& path, const ReadOptions& o = {});

/// Parses the bytes of a whole PCD file; `name` names it in errors.
core::PointCloud parse_pcd(const std::uint8_t* data, std::size_t size, const std::string& name,
                           const ReadOptions& o = {});

enum class PcdFormat { kAscii, kBinary };

/// Writes x, y, z and every field as F 4 fields; when "red", "green" and "blue"
/// are all present they are packed into one PCL "rgb" field instead.
void write_pcd(const std::string& path, const core::PointCloud& c, PcdFormat f = PcdFormat::kBinary);

/// The bytes write_pcd writes.
std::vector<std::uint8_t> serialize_pcd(const core::PointCloud& c, PcdFormat f = PcdFormat::kBinary);

}  // namespace sceneflow::io
