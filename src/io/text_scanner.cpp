#include "text_scanner.hpp"

#include <charconv>

namespace sceneflow::io::detail {

namespace {
bool is_space(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f'; }

std::string_view strip_plus(std::string_view token) {
  // from_chars rejects a leading '+', which some writers emit.
  if (token.size() > 1 && token[0] == '+' && token[1] != '-' && token[1] != '+') token.remove_prefix(1);
  return token;
}
}  // namespace

bool TextScanner::next_line(std::string_view& line) {
  if (p_ >= end_) return false;
  const char* start = p_;
  while (p_ < end_ && *p_ != '\n') ++p_;
  const char* stop = p_;
  if (p_ < end_) ++p_;  // the '\n'
  if (stop > start && stop[-1] == '\r') --stop;
  line = std::string_view(start, static_cast<std::size_t>(stop - start));
  return true;
}

bool TextScanner::next_token(std::string_view& token) {
  while (p_ < end_ && is_space(*p_)) ++p_;
  if (p_ >= end_) return false;
  const char* start = p_;
  while (p_ < end_ && !is_space(*p_)) ++p_;
  token = std::string_view(start, static_cast<std::size_t>(p_ - start));
  return true;
}

void split_words(std::string_view line, std::vector<std::string_view>& words) {
  words.clear();
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && is_space(line[i])) ++i;
    const std::size_t start = i;
    while (i < line.size() && !is_space(line[i])) ++i;
    if (i > start) words.push_back(line.substr(start, i - start));
  }
}

bool parse_double(std::string_view token, double& value) {
  token = strip_plus(token);
  const auto result = std::from_chars(token.data(), token.data() + token.size(), value);
  return result.ec == std::errc() && result.ptr == token.data() + token.size();
}

bool parse_float(std::string_view token, float& value) {
  token = strip_plus(token);
  const auto result = std::from_chars(token.data(), token.data() + token.size(), value);
  return result.ec == std::errc() && result.ptr == token.data() + token.size();
}

bool parse_int64(std::string_view token, std::int64_t& value) {
  token = strip_plus(token);
  const auto result = std::from_chars(token.data(), token.data() + token.size(), value);
  return result.ec == std::errc() && result.ptr == token.data() + token.size();
}

bool parse_uint64(std::string_view token, std::uint64_t& value) {
  token = strip_plus(token);
  const auto result = std::from_chars(token.data(), token.data() + token.size(), value);
  return result.ec == std::errc() && result.ptr == token.data() + token.size();
}

std::string printable(std::string_view text) {
  constexpr std::size_t kMax = 60;
  std::string out;
  for (std::size_t i = 0; i < text.size() && i < kMax; ++i) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c >= 0x20 && c < 0x7f) {
      out += static_cast<char>(c);
    } else {
      static const char* kHex = "0123456789abcdef";
      out += "\\x";
      out += kHex[c >> 4];
      out += kHex[c & 15];
    }
  }
  if (text.size() > kMax) out += "...";
  return out;
}

}  // namespace sceneflow::io::detail
