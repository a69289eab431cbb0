#pragma once
// Typed scalar columns of the record-based formats (PLY, PCD): one decode
// loop per column with the type switch outside the loop.

#include <cstddef>
#include <cstdint>
#include <string_view>

namespace sceneflow::io::detail {

enum class ScalarType { kInt8, kUInt8, kInt16, kUInt16, kInt32, kUInt32, kInt64, kUInt64, kFloat32, kFloat64 };

std::size_t scalar_size(ScalarType type);
bool is_float_type(ScalarType type);

/// out[i * out_stride] = value at base + i * stride, converted to float, for i < n.
void decode_column(ScalarType type, const std::uint8_t* base, std::size_t n, std::size_t stride, float* out,
                   std::size_t out_stride);

/// One little-endian value at `p`, converted to double.
double load_scalar(ScalarType type, const std::uint8_t* p);

/// Parses an ascii token as a value of `type` (integers must be integral and
/// in range); false when it is not.
bool parse_scalar(ScalarType type, std::string_view token, double& value);

}  // namespace sceneflow::io::detail
