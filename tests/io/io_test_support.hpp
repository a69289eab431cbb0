#pragma once
// Shared pieces of the io tests: per-test temporary folders, fixed-seed
// inputs, error-message checks and a hand-written zip encoder that serves as
// an independent reference for the .npz reader.

#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "sceneflow/core/error.hpp"
#include "sceneflow/core/point_cloud.hpp"

namespace sceneflow::io::testing {

/// A fresh folder under ::testing::TempDir(), named after the running test,
/// removed with everything in it when the object goes out of scope.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::string& path() const { return path_; }
  /// path() + "/" + name.
  std::string file(const std::string& name) const;

 private:
  std::string path_;
};

/// [n,3] points uniform in [-scale, scale], from `seed`.
core::Points random_points(std::int64_t n, std::uint32_t seed, float scale = 50.0f);
/// n values uniform in [lo, hi], from `seed`.
std::vector<float> random_values(std::int64_t n, std::uint32_t seed, float lo, float hi);
/// n integers uniform in [lo, hi], from `seed`.
std::vector<std::int32_t> random_labels(std::int64_t n, std::uint32_t seed, std::int32_t lo, std::int32_t hi);
/// n integer-valued floats uniform in [0, 255], from `seed` (colour channels).
std::vector<float> random_channel(std::int64_t n, std::uint32_t seed);

void write_bytes(const std::string& path, const std::vector<std::uint8_t>& bytes);
void write_text(const std::string& path, const std::string& text);
std::vector<std::uint8_t> to_bytes(const std::string& text);
std::vector<std::uint8_t> read_bytes(const std::string& path);

/// Bytes of a .npy file with the given raw header text (padded with spaces
/// and '\n' to a 64-byte boundary) and data, in format `major`.0.
std::vector<std::uint8_t> npy_bytes(const std::string& header, const std::vector<std::uint8_t>& data,
                                    int major = 1);

template <typename T>
std::vector<std::uint8_t> raw_bytes(const std::vector<T>& values) {
  std::vector<std::uint8_t> bytes(values.size() * sizeof(T));
  if (!bytes.empty()) std::memcpy(bytes.data(), values.data(), bytes.size());
  return bytes;
}

/// One member of a hand-built zip archive.
struct ZipMember {
  std::string name;
  std::vector<std::uint8_t> data;
  bool deflate = false;
  /// Local header with 0xFFFFFFFF sizes and a zip64 extra field, as Python's
  /// zipfile writes for numpy.savez (force_zip64).
  bool zip64_local = false;
};

/// A zip archive encoded directly from the specification (raw deflate via zlib).
std::vector<std::uint8_t> zip_bytes(const std::vector<ZipMember>& members);

/// The compression method of every local file header in `zip`, in order.
std::vector<int> zip_methods(const std::vector<std::uint8_t>& zip);

/// Exact equality of two point sets (shape and every value, NaN == NaN).
::testing::AssertionResult same_points(const core::Points& a, const core::Points& b);
::testing::AssertionResult same_values(const std::vector<float>& a, const std::vector<float>& b);

}  // namespace sceneflow::io::testing

/// Runs `statement`, which must throw core::FileError whose what() contains
/// both `path` and `phrase`.
#define EXPECT_FILE_ERROR(statement, path, phrase)                                                 \
  do {                                                                                             \
    try {                                                                                          \
      statement;                                                                                   \
      ADD_FAILURE() << "expected core::FileError containing '" << (phrase) << "'";                 \
    } catch (const ::sceneflow::core::FileError& error_) {                                         \
      const std::string what_ = error_.what();                                                     \
      EXPECT_NE(what_.find(path), std::string::npos) << "path missing from: " << what_;            \
      EXPECT_NE(what_.find(phrase), std::string::npos) << "phrase '" << (phrase) << "' missing from: " << what_; \
    }                                                                                              \
  } while (false)
