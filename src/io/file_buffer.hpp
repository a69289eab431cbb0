#pragma once
// The bytes of a whole file in one uninitialised allocation: the readers'
// hot path, which a zero-filled std::vector would slow down measurably.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

namespace sceneflow::io::detail {

struct FileBuffer {
  std::unique_ptr<std::uint8_t[]> data;
  std::size_t size = 0;
};

/// Reads the whole file; errors as read_file_bytes.
FileBuffer read_file_buffer(const std::string& path);

}  // namespace sceneflow::io::detail
