#pragma once
/// NumPy .npy arrays: parsing (format 1.0, 2.0 and 3.0, C and Fortran order,
/// little-endian) and writing (format 1.0, or 2.0 when the header needs it).

#include <cstddef>
#include <cstring>
#include <cstdint>
#include <string>
#include <type_traits>
#include <vector>

#include "sceneflow/core/error.hpp"

namespace sceneflow::io {

/// The element types the library reads and writes ('|b1', '|u1', '<i4',
/// '<i8', '<f4', '<f8' in NumPy's notation).
enum class DType { kBool, kUInt8, kInt32, kInt64, kFloat32, kFloat64 };

/// Bytes per element of `dtype`.
std::size_t dtype_size(DType dtype);
/// "bool", "uint8", "int32", "int64", "float32" or "float64".
std::string dtype_name(DType dtype);
/// True for kFloat32 and kFloat64.
bool is_floating(DType dtype);

namespace detail {
template <typename T>
struct DTypeOf;
template <> struct DTypeOf<bool> { static constexpr DType kValue = DType::kBool; };
template <> struct DTypeOf<std::uint8_t> { static constexpr DType kValue = DType::kUInt8; };
template <> struct DTypeOf<std::int32_t> { static constexpr DType kValue = DType::kInt32; };
template <> struct DTypeOf<std::int64_t> { static constexpr DType kValue = DType::kInt64; };
template <> struct DTypeOf<float> { static constexpr DType kValue = DType::kFloat32; };
template <> struct DTypeOf<double> { static constexpr DType kValue = DType::kFloat64; };
/// Product of `shape`; throws core::Error on a negative extent or overflow.
std::int64_t checked_numel(const std::vector<std::int64_t>& shape);
}  // namespace detail

/// An n-d array as stored in a .npy file. After parsing it is always held in
/// C (row-major) order and little-endian, whatever the file used.
struct NpyArray {
  DType dtype = DType::kFloat32;
  std::vector<std::int64_t> shape;   ///< () is a scalar (numel 1)
  std::vector<std::uint8_t> bytes;   ///< numel() * dtype_size(dtype) bytes

  /// Number of elements: the product of `shape`.
  std::int64_t numel() const;

  /// Packs `values` (C order) as an array of `shape`; T is one of bool,
  /// uint8_t, int32_t, int64_t, float, double. Throws core::Error when the
  /// shape does not hold exactly values.size() elements.
  template <typename T>
  static NpyArray from_vector(std::vector<T> values, std::vector<std::int64_t> shape);

  /// Every element converted to float32 (bool -> 0/1); any dtype.
  std::vector<float> to_float32() const;
  /// Every element converted to int64; integer and bool dtypes only,
  /// otherwise throws core::Error.
  std::vector<std::int64_t> to_int64() const;
};

/// Parses the bytes of a whole .npy file. Throws core::FileError naming
/// `name_for_errors` on a malformed header, an unsupported or big-endian
/// dtype, a size that does not match the shape, or trailing bytes.
NpyArray parse_npy(const std::uint8_t* data, std::size_t size, const std::string& name_for_errors);

/// The bytes of a .npy file holding `array` (format 1.0; 2.0 if the header
/// is longer than 65535 bytes), header padded to a multiple of 64 as NumPy does.
std::vector<std::uint8_t> serialize_npy(const NpyArray& array);

/// Reads a .npy file; throws core::FileError (path + reason).
NpyArray read_npy(const std::string& path);

/// Writes a .npy file atomically; throws core::FileError (path + reason).
void write_npy(const std::string& path, const NpyArray& array);

template <typename T>
NpyArray NpyArray::from_vector(std::vector<T> values, std::vector<std::int64_t> shape) {
  NpyArray array;
  array.dtype = detail::DTypeOf<T>::kValue;
  const std::int64_t numel = detail::checked_numel(shape);
  if (numel != static_cast<std::int64_t>(values.size())) {
    throw core::Error("NpyArray::from_vector: shape holds " + std::to_string(numel) +
                      " elements but " + std::to_string(values.size()) + " values were given");
  }
  array.shape = std::move(shape);
  array.bytes.resize(values.size() * sizeof(T));
  if constexpr (std::is_same_v<T, bool>) {
    // std::vector<bool> is bit-packed; NumPy stores one byte per element.
    for (std::size_t i = 0; i < values.size(); ++i) array.bytes[i] = values[i] ? 1 : 0;
  } else {
    // The library only targets little-endian hosts, so the in-memory layout
    // is already NumPy's '<' layout.
    if (!values.empty()) std::memcpy(array.bytes.data(), values.data(), array.bytes.size());
  }
  return array;
}

}  // namespace sceneflow::io
