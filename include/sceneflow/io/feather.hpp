#pragma once
/// Arrow IPC files (Feather v2: "ARROW1" magic, record batches, footer) and
/// Arrow IPC streams, read into flat columns with all record batches
/// concatenated. Supported columns: bool, int8..int64, uint8..uint64,
/// float16/32/64, utf8, large utf8 and timestamp (int64 in the field's unit);
/// buffers may be LZ4-frame or ZSTD compressed. Nested types, dictionaries
/// and big-endian data are rejected. The bytes are untrusted: every failure is
/// a core::FileError "<name>: <what is wrong>".

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace sceneflow::io {

/// Arrow type of a decoded column.
enum class ArrowType {
  kBool,
  kInt8,
  kInt16,
  kInt32,
  kInt64,
  kUInt8,
  kUInt16,
  kUInt32,
  kUInt64,
  kFloat16,
  kFloat32,
  kFloat64,
  kUtf8,
  kLargeUtf8,
  kTimestamp,  ///< int64 values in the unit of the schema field
};

/// Lower-case name of `type` as errors print it ("float32", "large_utf8").
std::string arrow_type_name(ArrowType type);

/// The columns of an Arrow table. Lookups by name throw core::FileError
/// naming the file and the column when it is missing or its name appears
/// more than once in the schema.
class FeatherTable {
 public:
  /// No columns, no rows.
  FeatherTable();

  /// Rows of every column (sum over record batches).
  std::int64_t num_rows() const;
  /// Column names in schema order.
  std::vector<std::string> column_names() const;
  bool has_column(const std::string& name) const;
  ArrowType type(const std::string& name) const;
  /// Null rows of the column.
  std::int64_t null_count(const std::string& name) const;

  /// Any numeric, bool or timestamp column as [num_rows] float64; float16 is
  /// decoded exactly, nulls become NaN, 64-bit integers round to nearest.
  std::vector<double> numbers(const std::string& name) const;
  /// As numbers(), rounded to float32 (overflow gives ±inf).
  std::vector<float> floats(const std::string& name) const;
  /// Integer, timestamp or bool column as [num_rows] int64, exactly; throws on
  /// a null, on a floating-point column and on a uint64 above int64 max.
  std::vector<std::int64_t> integers(const std::string& name) const;
  /// utf8 or large utf8 column as [num_rows] strings (bytes as stored); nulls
  /// become "".
  std::vector<std::string> strings(const std::string& name) const;

  struct Data;  // the decoded columns, defined in feather.cpp

 private:
  explicit FeatherTable(std::shared_ptr<const Data> data);
  friend FeatherTable parse_feather(const std::uint8_t* data, std::size_t size, const std::string& name);

  std::shared_ptr<const Data> data_;
};

/// Reads an Arrow IPC file or stream from `path`.
FeatherTable read_feather(const std::string& path);
/// Parses the bytes of an Arrow IPC file or stream; `name` names it in errors.
FeatherTable parse_feather(const std::uint8_t* data, std::size_t size, const std::string& name);

}  // namespace sceneflow::io
