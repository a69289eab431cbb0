#include "scalar_column.hpp"

#include <cstring>
#include <limits>
#include <type_traits>

#include "text_scanner.hpp"

namespace sceneflow::io::detail {

std::size_t scalar_size(ScalarType type) {
  switch (type) {
    case ScalarType::kInt8:
    case ScalarType::kUInt8: return 1;
    case ScalarType::kInt16:
    case ScalarType::kUInt16: return 2;
    case ScalarType::kInt32:
    case ScalarType::kUInt32:
    case ScalarType::kFloat32: return 4;
    case ScalarType::kInt64:
    case ScalarType::kUInt64:
    case ScalarType::kFloat64: return 8;
  }
  return 0;
}

bool is_float_type(ScalarType type) { return type == ScalarType::kFloat32 || type == ScalarType::kFloat64; }

namespace {

template <typename T>
T load(const std::uint8_t* p) {
  T value;
  std::memcpy(&value, p, sizeof(T));  // records are packed: no alignment to rely on
  return value;
}

template <typename T>
void decode(const std::uint8_t* base, std::size_t n, std::size_t stride, float* out, std::size_t out_stride) {
  for (std::size_t i = 0; i < n; ++i) out[i * out_stride] = static_cast<float>(load<T>(base + i * stride));
}

template <typename T>
bool parse_integer(std::string_view token, double& value) {
  if constexpr (std::is_signed_v<T>) {
    std::int64_t v = 0;
    if (!parse_int64(token, v) || v < std::numeric_limits<T>::min() || v > std::numeric_limits<T>::max()) return false;
    value = static_cast<double>(v);
  } else {
    std::uint64_t v = 0;
    if (token.size() > 0 && token[0] == '-') return false;
    if (!parse_uint64(token, v) || v > std::numeric_limits<T>::max()) return false;
    value = static_cast<double>(v);
  }
  return true;
}

}  // namespace

void decode_column(ScalarType type, const std::uint8_t* base, std::size_t n, std::size_t stride, float* out,
                   std::size_t out_stride) {
  switch (type) {
    case ScalarType::kInt8: decode<std::int8_t>(base, n, stride, out, out_stride); break;
    case ScalarType::kUInt8: decode<std::uint8_t>(base, n, stride, out, out_stride); break;
    case ScalarType::kInt16: decode<std::int16_t>(base, n, stride, out, out_stride); break;
    case ScalarType::kUInt16: decode<std::uint16_t>(base, n, stride, out, out_stride); break;
    case ScalarType::kInt32: decode<std::int32_t>(base, n, stride, out, out_stride); break;
    case ScalarType::kUInt32: decode<std::uint32_t>(base, n, stride, out, out_stride); break;
    case ScalarType::kInt64: decode<std::int64_t>(base, n, stride, out, out_stride); break;
    case ScalarType::kUInt64: decode<std::uint64_t>(base, n, stride, out, out_stride); break;
    case ScalarType::kFloat32: decode<float>(base, n, stride, out, out_stride); break;
    case ScalarType::kFloat64: decode<double>(base, n, stride, out, out_stride); break;
  }
}

double load_scalar(ScalarType type, const std::uint8_t* p) {
  switch (type) {
    case ScalarType::kInt8: return load<std::int8_t>(p);
    case ScalarType::kUInt8: return load<std::uint8_t>(p);
    case ScalarType::kInt16: return load<std::int16_t>(p);
    case ScalarType::kUInt16: return load<std::uint16_t>(p);
    case ScalarType::kInt32: return load<std::int32_t>(p);
    case ScalarType::kUInt32: return load<std::uint32_t>(p);
    case ScalarType::kInt64: return static_cast<double>(load<std::int64_t>(p));
    case ScalarType::kUInt64: return static_cast<double>(load<std::uint64_t>(p));
    case ScalarType::kFloat32: return load<float>(p);
    case ScalarType::kFloat64: return load<double>(p);
  }
  return 0.0;
}

bool parse_scalar(ScalarType type, std::string_view token, double& value) {
  switch (type) {
    case ScalarType::kInt8: return parse_integer<std::int8_t>(token, value);
    case ScalarType::kUInt8: return parse_integer<std::uint8_t>(token, value);
    case ScalarType::kInt16: return parse_integer<std::int16_t>(token, value);
    case ScalarType::kUInt16: return parse_integer<std::uint16_t>(token, value);
    case ScalarType::kInt32: return parse_integer<std::int32_t>(token, value);
    case ScalarType::kUInt32: return parse_integer<std::uint32_t>(token, value);
    case ScalarType::kInt64: return parse_integer<std::int64_t>(token, value);
    case ScalarType::kUInt64: return parse_integer<std::uint64_t>(token, value);
    case ScalarType::kFloat32: {
      // Parsed as float directly: text written as the shortest float form
      // must give back the same bits (PCL's packed rgb relies on it).
      float f = 0.0f;
      if (!parse_float(token, f)) return false;
      value = f;
      return true;
    }
    case ScalarType::kFloat64: return parse_double(token, value);
  }
  return false;
}

}  // namespace sceneflow::io::detail
