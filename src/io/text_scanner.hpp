#pragma once
// Reading the text parts of PLY and PCD files (headers, ascii bodies)
// straight from the byte buffer, without iostreams.

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace sceneflow::io::detail {

class TextScanner {
 public:
  TextScanner(const std::uint8_t* data, std::size_t size)
      : begin_(reinterpret_cast<const char*>(data)), p_(begin_), end_(begin_ + size) {}

  /// The next line without its "\n" or "\r\n"; false at the end of the data.
  bool next_line(std::string_view& line);
  /// The next whitespace-separated token; false at the end of the data.
  bool next_token(std::string_view& token);
  /// Bytes consumed so far.
  std::size_t position() const { return static_cast<std::size_t>(p_ - begin_); }
  std::size_t remaining() const { return static_cast<std::size_t>(end_ - p_); }

 private:
  const char* begin_;
  const char* p_;
  const char* end_;
};

/// Whitespace-separated words of `line` (into `words`, which is cleared first).
void split_words(std::string_view line, std::vector<std::string_view>& words);

/// Parses the whole token as a number ("+1", "-2.5e3", "nan", "inf" accepted).
bool parse_double(std::string_view token, double& value);
bool parse_float(std::string_view token, float& value);
bool parse_int64(std::string_view token, std::int64_t& value);
bool parse_uint64(std::string_view token, std::uint64_t& value);

/// `text` with non-printable characters escaped and cut to a readable length,
/// for quoting file content in error messages.
std::string printable(std::string_view text);

}  // namespace sceneflow::io::detail
