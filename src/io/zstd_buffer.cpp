#include "zstd_buffer.hpp"

#include <zstd.h>

#include <algorithm>
#include <cctype>
#include <cstring>
#include <memory>

#include "sceneflow/core/error.hpp"

namespace sceneflow::io::detail {

namespace {

struct StreamFreer {
  void operator()(ZSTD_DStream* s) const { ZSTD_freeDStream(s); }
};

constexpr std::uint32_t kZstdMagic = 0xFD2FB528u;
constexpr std::uint32_t kSkippableMagicMask = 0xFFFFFFF0u;
constexpr std::uint32_t kSkippableMagic = 0x184D2A50u;

}  // namespace

bool is_zstd_path(const std::string& path) {
  if (path.size() < 4) return false;
  std::string tail = path.substr(path.size() - 4);
  std::transform(tail.begin(), tail.end(), tail.begin(), [](unsigned char c) { return std::tolower(c); });
  return tail == ".zst";
}

std::string without_zstd_suffix(const std::string& path) {
  return is_zstd_path(path) ? path.substr(0, path.size() - 4) : path;
}

FileBuffer decompress_zstd(const FileBuffer& compressed, const std::string& path, std::size_t max_bytes) {
  std::uint32_t magic = 0;
  if (compressed.size >= 4) std::memcpy(&magic, compressed.data.get(), 4);  // little-endian on every target
  if (compressed.size < 4 || (magic != kZstdMagic && (magic & kSkippableMagicMask) != kSkippableMagic)) {
    throw core::FileError(path, "is named .zst but is not zstd-compressed data");
  }
  // The frame header's content size, when it has one, sizes the output at once; else grow as we go.
  std::size_t capacity = std::size_t{1} << 20;
  const unsigned long long declared = ZSTD_getFrameContentSize(compressed.data.get(), compressed.size);
  if (declared != ZSTD_CONTENTSIZE_UNKNOWN && declared != ZSTD_CONTENTSIZE_ERROR) {
    if (declared > max_bytes) {
      throw core::FileError(path, "zstd frame declares " + std::to_string(declared) +
                                      " bytes, more than the reader's limit of " + std::to_string(max_bytes));
    }
    capacity = static_cast<std::size_t>(declared) + 1;  // one spare byte to see the end without growing
  }
  std::unique_ptr<ZSTD_DStream, StreamFreer> stream(ZSTD_createDStream());
  if (!stream) throw core::FileError(path, "cannot allocate a zstd decoder");
  ZSTD_initDStream(stream.get());

  FileBuffer out;
  out.data.reset(new std::uint8_t[capacity]);
  ZSTD_inBuffer in{compressed.data.get(), compressed.size, 0};
  std::size_t pending = 1;  // ZSTD_decompressStream's hint: 0 once a frame is complete
  for (;;) {
    if (out.size == capacity) {
      if (capacity >= max_bytes) {
        throw core::FileError(path, "zstd data inflates past the reader's limit of " + std::to_string(max_bytes) +
                                        " bytes");
      }
      const std::size_t grown = std::min(max_bytes, capacity * 2);
      std::unique_ptr<std::uint8_t[]> bigger(new std::uint8_t[grown]);
      std::memcpy(bigger.get(), out.data.get(), out.size);
      out.data = std::move(bigger);
      capacity = grown;
    }
    ZSTD_outBuffer dst{out.data.get(), capacity, out.size};
    pending = ZSTD_decompressStream(stream.get(), &dst, &in);
    if (ZSTD_isError(pending)) {
      throw core::FileError(path, std::string("corrupt zstd data: ") + ZSTD_getErrorName(pending));
    }
    out.size = dst.pos;
    // With all input read and room left in the output, the decoder holds nothing more back.
    if (in.pos == in.size && out.size < capacity) break;
  }
  if (pending != 0) throw core::FileError(path, "truncated zstd data (the last frame is incomplete)");
  return out;
}

}  // namespace sceneflow::io::detail
