#pragma once
/// Whole-file reads and crash-safe whole-file writes.

#include <cstdint>
#include <string>
#include <vector>

namespace sceneflow::io {

/// Writes `bytes` to "<path>.tmp.<pid>" and renames it onto `path`, so an
/// interrupted write never leaves a partial file under the final name.
/// Throws core::FileError (path + reason) and removes the temporary on failure.
void write_file_atomically(const std::string& path, const std::vector<std::uint8_t>& bytes);

/// The whole content of a regular file. Throws core::FileError with
/// "no such file", "is a directory", "cannot open: ..." or "read failed: ...".
std::vector<std::uint8_t> read_file_bytes(const std::string& path);

}  // namespace sceneflow::io
