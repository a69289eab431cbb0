#pragma once
// RAII for libzip's handles, shared by the zip-based readers.

#include <zip.h>

#include <cstdint>
#include <memory>
#include <string>

namespace sceneflow::io::detail {

/// Deflate cannot expand data more than this: a member claiming more than its compressed bytes times this is corrupt.
constexpr std::uint64_t kMaxDeflateRatio = 1032;

struct ArchiveDiscarder {
  void operator()(zip_t* archive) const { zip_discard(archive); }
};
struct MemberCloser {
  void operator()(zip_file_t* file) const { zip_fclose(file); }
};
struct SourceFreer {
  void operator()(zip_source_t* source) const { zip_source_free(source); }
};
using ArchivePtr = std::unique_ptr<zip_t, ArchiveDiscarder>;
using MemberPtr = std::unique_ptr<zip_file_t, MemberCloser>;
using SourcePtr = std::unique_ptr<zip_source_t, SourceFreer>;

/// RAII for zip_error_t, which may own a message string.
struct ZipError {
  zip_error_t error;
  ZipError() { zip_error_init(&error); }
  ~ZipError() { zip_error_fini(&error); }
  ZipError(const ZipError&) = delete;
  ZipError& operator=(const ZipError&) = delete;
  std::string text() { return zip_error_strerror(&error); }
};

}  // namespace sceneflow::io::detail
