#include "sceneflow/io/atomic_file.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <system_error>

#include "file_buffer.hpp"
#include "zstd_buffer.hpp"
#include "sceneflow/core/error.hpp"

namespace sceneflow::io {

namespace {

struct FileCloser {
  void operator()(std::FILE* f) const { std::fclose(f); }
};
using FilePtr = std::unique_ptr<std::FILE, FileCloser>;

std::string errno_text() { return std::strerror(errno); }

}  // namespace

void write_file_atomically(const std::string& path, const std::vector<std::uint8_t>& bytes) {
  const std::string tmp = path + ".tmp." + std::to_string(static_cast<long>(::getpid()));
  {
    FilePtr file(std::fopen(tmp.c_str(), "wb"));
    if (!file) throw core::FileError(path, "cannot create temporary file '" + tmp + "': " + errno_text());
    const bool written = bytes.empty() || std::fwrite(bytes.data(), 1, bytes.size(), file.get()) == bytes.size();
    const int write_errno = errno;
    // fclose flushes; a full disk may only show up here.
    const bool closed = std::fclose(file.release()) == 0;
    if (!written || !closed) {
      std::remove(tmp.c_str());
      throw core::FileError(path, std::string("write failed: ") + std::strerror(written ? errno : write_errno));
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string reason = "cannot rename '" + tmp + "' onto it: " + errno_text();
    std::remove(tmp.c_str());
    throw core::FileError(path, reason);
  }
}

namespace detail {

FileBuffer read_file_buffer(const std::string& path) {
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (status.type() == std::filesystem::file_type::not_found) throw core::FileError(path, "no such file");
  if (status.type() == std::filesystem::file_type::directory) {
    throw core::FileError(path, "is a directory, expected a file");
  }
  FilePtr file(std::fopen(path.c_str(), "rb"));
  if (!file) throw core::FileError(path, "cannot open: " + errno_text());
  std::size_t capacity = std::size_t{1} << 16;
  if (status.type() == std::filesystem::file_type::regular) {
    const auto size = std::filesystem::file_size(path, ec);
    // One spare byte lets the first read already see EOF for a file of the expected size.
    if (!ec) capacity = static_cast<std::size_t>(size) + 1;
  }
  FileBuffer buffer;
  buffer.data.reset(new std::uint8_t[capacity]);
  // Read to EOF, growing if the file is longer than its size said (or reports none, like a pipe).
  for (;;) {
    const std::size_t want = capacity - buffer.size;
    const std::size_t got = std::fread(buffer.data.get() + buffer.size, 1, want, file.get());
    buffer.size += got;
    if (got < want) break;
    const std::size_t grown = capacity + capacity / 2 + 1;
    std::unique_ptr<std::uint8_t[]> bigger(new std::uint8_t[grown]);
    std::memcpy(bigger.get(), buffer.data.get(), buffer.size);
    buffer.data = std::move(bigger);
    capacity = grown;
  }
  if (std::ferror(file.get())) throw core::FileError(path, "read failed: " + errno_text());
  if (is_zstd_path(path)) return decompress_zstd(buffer, path);
  return buffer;
}

}  // namespace detail

std::vector<std::uint8_t> read_file_bytes(const std::string& path) {
  const detail::FileBuffer buffer = detail::read_file_buffer(path);
  return std::vector<std::uint8_t>(buffer.data.get(), buffer.data.get() + buffer.size);
}

}  // namespace sceneflow::io
