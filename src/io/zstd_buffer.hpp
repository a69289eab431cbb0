#pragma once
// Transparent zstd: every reader takes its bytes from read_file_buffer, which inflates a file whose name ends in
// ".zst" (any case) before the format parser sees it, so "sweep.bin.zst" reads as "sweep.bin" would.

#include <string>

#include "file_buffer.hpp"

namespace sceneflow::io::detail {

/// True when `path` ends in ".zst" (case-insensitive).
bool is_zstd_path(const std::string& path);

/// `path` without a trailing ".zst" (case-insensitive); unchanged otherwise.
std::string without_zstd_suffix(const std::string& path);

/// Inflates the zstd frames of `compressed` (concatenated frames are joined, as the zstd tool does). Throws
/// core::FileError naming `path` for data that is not zstd, corrupt or truncated, and for output beyond
/// `max_bytes` (a guard against decompression bombs).
FileBuffer decompress_zstd(const FileBuffer& compressed, const std::string& path,
                           std::size_t max_bytes = std::size_t{1} << 34);

}  // namespace sceneflow::io::detail
