#pragma once
/// The directory and stored members of a zip archive held in memory, via libzip: what a reader needs to check an
/// archive before handing it to a library that trusts the sizes it records (LibTorch's model archives).

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace sceneflow::io {

struct ZipEntry {
  std::string name;
  std::uint64_t size = 0;             ///< uncompressed bytes, as the central directory records them
  std::uint64_t compressed_size = 0;  ///< bytes in the file
  bool stored = false;                ///< kept uncompressed (method 0)
  bool encrypted = false;
};

class ZipReader {
 public:
  /// Opens `size` bytes at `data` (not copied: they must outlive the reader) with libzip's consistency checks.
  /// Throws core::FileError naming `name_for_errors` for anything that is not a consistent zip archive.
  ZipReader(const std::uint8_t* data, std::size_t size, std::string name_for_errors);
  ~ZipReader();
  ZipReader(const ZipReader&) = delete;
  ZipReader& operator=(const ZipReader&) = delete;

  const std::vector<ZipEntry>& entries() const { return entries_; }

  /// The bytes of entry `index` (stored or deflated, not encrypted), which may claim at most `max_size` bytes and
  /// no more than its compressed bytes can hold (checked before anything is allocated); the CRC is verified.
  /// Throws core::FileError naming the archive and the member.
  std::vector<std::uint8_t> read(std::size_t index, std::size_t max_size) const;

 private:
  struct Archive;
  std::unique_ptr<Archive> archive_;
  std::string name_;
  std::vector<ZipEntry> entries_;
};

}  // namespace sceneflow::io
