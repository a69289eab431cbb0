#include "sceneflow/io/npy.hpp"

#include <algorithm>
#include <cstring>
#include <limits>

#include "file_buffer.hpp"
#include "npy_header.hpp"
#include "sceneflow/core/error.hpp"
#include "sceneflow/io/arrays.hpp"
#include "sceneflow/io/atomic_file.hpp"

namespace sceneflow::io {

// Arrays are held little-endian and copied to and from host memory as is.
static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "sceneflow::io assumes a little-endian host");

std::size_t dtype_size(DType dtype) {
  switch (dtype) {
    case DType::kBool:
    case DType::kUInt8: return 1;
    case DType::kInt32:
    case DType::kFloat32: return 4;
    case DType::kInt64:
    case DType::kFloat64: return 8;
  }
  return 0;
}

std::string dtype_name(DType dtype) {
  switch (dtype) {
    case DType::kBool: return "bool";
    case DType::kUInt8: return "uint8";
    case DType::kInt32: return "int32";
    case DType::kInt64: return "int64";
    case DType::kFloat32: return "float32";
    case DType::kFloat64: return "float64";
  }
  return "unknown";
}

bool is_floating(DType dtype) { return dtype == DType::kFloat32 || dtype == DType::kFloat64; }

namespace detail {
std::int64_t checked_numel(const std::vector<std::int64_t>& shape) {
  std::int64_t numel = 1;
  for (std::int64_t extent : shape) {
    if (extent < 0) throw core::Error("negative extent in shape " + shape_text(shape));
    if (extent != 0 && numel > std::numeric_limits<std::int64_t>::max() / extent) {
      throw core::Error("shape " + shape_text(shape) + " has too many elements");
    }
    numel *= extent;
  }
  return numel;
}
}  // namespace detail

std::int64_t NpyArray::numel() const { return detail::checked_numel(shape); }

namespace {

template <typename From, typename To>
void convert_into(const std::uint8_t* bytes, std::size_t n, To* out) {
  const From* in = reinterpret_cast<const From*>(bytes);  // bytes come from a vector: suitably aligned
  for (std::size_t i = 0; i < n; ++i) out[i] = static_cast<To>(in[i]);
}

std::size_t element_count(const NpyArray& a) {
  const std::size_t n = a.bytes.size() / dtype_size(a.dtype);
  if (static_cast<std::int64_t>(n) != a.numel() || n * dtype_size(a.dtype) != a.bytes.size()) {
    throw core::Error("NpyArray holds " + std::to_string(a.bytes.size()) + " bytes, which does not match " +
                      dtype_name(a.dtype) + " " + shape_text(a.shape));
  }
  return n;
}

}  // namespace

std::vector<float> NpyArray::to_float32() const {
  const std::size_t n = element_count(*this);
  std::vector<float> out(n);
  switch (dtype) {
    case DType::kBool:
      for (std::size_t i = 0; i < n; ++i) out[i] = bytes[i] != 0 ? 1.0f : 0.0f;
      break;
    case DType::kUInt8: convert_into<std::uint8_t>(bytes.data(), n, out.data()); break;
    case DType::kInt32: convert_into<std::int32_t>(bytes.data(), n, out.data()); break;
    case DType::kInt64: convert_into<std::int64_t>(bytes.data(), n, out.data()); break;
    case DType::kFloat32:
      if (n > 0) std::memcpy(out.data(), bytes.data(), n * sizeof(float));
      break;
    case DType::kFloat64: convert_into<double>(bytes.data(), n, out.data()); break;
  }
  return out;
}

std::vector<std::int64_t> NpyArray::to_int64() const {
  if (is_floating(dtype)) throw core::Error("to_int64: dtype " + dtype_name(dtype) + " is not an integer type");
  const std::size_t n = element_count(*this);
  std::vector<std::int64_t> out(n);
  switch (dtype) {
    case DType::kBool:
      for (std::size_t i = 0; i < n; ++i) out[i] = bytes[i] != 0 ? 1 : 0;
      break;
    case DType::kUInt8: convert_into<std::uint8_t>(bytes.data(), n, out.data()); break;
    case DType::kInt32: convert_into<std::int32_t>(bytes.data(), n, out.data()); break;
    case DType::kInt64:
      if (n > 0) std::memcpy(out.data(), bytes.data(), n * sizeof(std::int64_t));
      break;
    default: break;
  }
  return out;
}

namespace {

constexpr char kMagic[] = "\x93NUMPY";
constexpr std::size_t kMagicSize = 6;
constexpr std::size_t kAlign = 64;

/// A strict reader of the one Python literal NumPy writes as the header:
/// {'descr': <str>, 'fortran_order': <bool>, 'shape': <tuple of ints>}.
class HeaderParser {
 public:
  HeaderParser(const char* begin, const char* end, const std::string& name)
      : p_(begin), end_(end), name_(name) {}

  void parse(std::string& descr, bool& fortran_order, std::vector<std::int64_t>& shape) {
    bool have_descr = false, have_order = false, have_shape = false;
    skip_space();
    expect('{');
    for (;;) {
      skip_space();
      if (peek() == '}') break;
      const std::string key = parse_string("a key");
      skip_space();
      expect(':');
      skip_space();
      if (key == "descr") {
        if (have_descr) fail("key 'descr' appears twice");
        if (peek() == '[') fail("structured dtypes are not supported (descr is a list)");
        descr = parse_string("the descr string");
        have_descr = true;
      } else if (key == "fortran_order") {
        if (have_order) fail("key 'fortran_order' appears twice");
        fortran_order = parse_bool();
        have_order = true;
      } else if (key == "shape") {
        if (have_shape) fail("key 'shape' appears twice");
        shape = parse_shape();
        have_shape = true;
      } else {
        fail("unexpected key '" + key + "'");
      }
      skip_space();
      if (peek() == ',') {
        ++p_;
        continue;
      }
      if (peek() != '}') fail("expected ',' or '}' after the value of '" + key + "'");
    }
    ++p_;  // '}'
    while (p_ < end_) {
      const char c = *p_++;
      if (c != ' ' && c != '\n' && c != '\t' && c != '\r' && c != '\0') fail("unexpected text after the header dict");
    }
    if (!have_descr) fail("missing key 'descr'");
    if (!have_order) fail("missing key 'fortran_order'");
    if (!have_shape) fail("missing key 'shape'");
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw core::FileError(name_, "malformed .npy header: " + what);
  }
  char peek() const { return p_ < end_ ? *p_ : '\0'; }
  void skip_space() {
    while (p_ < end_ && (*p_ == ' ' || *p_ == '\t' || *p_ == '\n' || *p_ == '\r')) ++p_;
  }
  void expect(char c) {
    if (peek() != c || p_ >= end_) fail(std::string("expected '") + c + "'");
    ++p_;
  }
  std::string parse_string(const char* what) {
    const char quote = peek();
    if (p_ >= end_ || (quote != '\'' && quote != '"')) fail(std::string("expected ") + what);
    ++p_;
    const char* start = p_;
    while (p_ < end_ && *p_ != quote) {
      if (*p_ == '\\' || *p_ == '\n') fail(std::string("unsupported character in ") + what);
      ++p_;
    }
    if (p_ >= end_) fail(std::string("unterminated ") + what);
    std::string value(start, p_);
    ++p_;
    return value;
  }
  bool parse_bool() {
    auto match = [&](const char* word) {
      const std::size_t n = std::strlen(word);
      if (static_cast<std::size_t>(end_ - p_) >= n && std::memcmp(p_, word, n) == 0) {
        p_ += n;
        return true;
      }
      return false;
    };
    if (match("True")) return true;
    if (match("False")) return false;
    fail("fortran_order must be True or False");
  }
  std::vector<std::int64_t> parse_shape() {
    std::vector<std::int64_t> shape;
    expect('(');
    bool trailing_comma = false;
    for (;;) {
      skip_space();
      if (peek() == ')') break;
      if (!(peek() >= '0' && peek() <= '9') || p_ >= end_) fail("shape must be a tuple of non-negative integers");
      std::int64_t value = 0;
      while (p_ < end_ && *p_ >= '0' && *p_ <= '9') {
        const int digit = *p_ - '0';
        if (value > (std::numeric_limits<std::int64_t>::max() - digit) / 10) fail("shape extent too large");
        value = value * 10 + digit;
        ++p_;
      }
      shape.push_back(value);
      skip_space();
      trailing_comma = false;
      if (peek() == ',') {
        ++p_;
        trailing_comma = true;
        continue;
      }
      if (peek() != ')') fail("expected ',' or ')' in shape");
    }
    ++p_;  // ')'
    // Python reads "(3)" as the integer 3, not a tuple.
    if (shape.size() == 1 && !trailing_comma) fail("shape '(n)' is not a tuple; expected '(n,)'");
    return shape;
  }

  const char* p_;
  const char* end_;
  const std::string& name_;
};

DType dtype_from_descr(const std::string& descr, const std::string& name) {
  std::string body = descr;
  char order = '=';
  if (!body.empty() && (body[0] == '<' || body[0] == '>' || body[0] == '|' || body[0] == '=')) {
    order = body[0];
    body = body.substr(1);
  }
  DType dtype;
  if (body == "b1" || body == "?") dtype = DType::kBool;
  else if (body == "u1") dtype = DType::kUInt8;
  else if (body == "i4") dtype = DType::kInt32;
  else if (body == "i8") dtype = DType::kInt64;
  else if (body == "f4") dtype = DType::kFloat32;
  else if (body == "f8") dtype = DType::kFloat64;
  else {
    throw core::FileError(name, "unsupported dtype '" + descr +
                                    "' (supported: '|b1', '|u1', '<i4', '<i8', '<f4', '<f8')");
  }
  if (order == '>' && dtype_size(dtype) > 1) {
    throw core::FileError(name, "big-endian dtype '" + descr + "' is not supported (save it little-endian, e.g. '<" +
                                    body + "')");
  }
  return dtype;
}

/// Copies Fortran-order elements into C order.
template <typename T>
void fortran_to_c(const std::uint8_t* src_bytes, std::uint8_t* dst_bytes, const std::vector<std::int64_t>& shape) {
  const T* src = reinterpret_cast<const T*>(src_bytes);
  T* dst = reinterpret_cast<T*>(dst_bytes);
  const std::size_t ndim = shape.size();
  std::vector<std::int64_t> f_stride(ndim, 1);
  for (std::size_t k = 1; k < ndim; ++k) f_stride[k] = f_stride[k - 1] * shape[k - 1];
  std::vector<std::int64_t> index(ndim, 0);
  const std::int64_t inner = shape[ndim - 1];
  const std::int64_t inner_stride = f_stride[ndim - 1];
  std::int64_t outer_offset = 0;  // source offset of index[0..ndim-2], index[ndim-1] = 0
  for (;;) {
    const T* s = src + outer_offset;
    for (std::int64_t i = 0; i < inner; ++i) *dst++ = s[i * inner_stride];
    // Odometer over the leading ndim-1 dimensions, last of them fastest.
    std::size_t k = ndim - 1;
    for (;;) {
      if (k == 0) return;
      --k;
      if (++index[k] < shape[k]) {
        outer_offset += f_stride[k];
        break;
      }
      outer_offset -= (shape[k] - 1) * f_stride[k];
      index[k] = 0;
    }
  }
}

void read_le_length(const std::uint8_t* p, std::size_t n, std::size_t& out) {
  out = 0;
  for (std::size_t i = 0; i < n; ++i) out |= static_cast<std::size_t>(p[i]) << (8 * i);
}

}  // namespace

namespace detail {

std::size_t npy_header_size(const std::uint8_t* data, std::size_t available, std::size_t file_size,
                            const std::string& name) {
  if (available < kMagicSize || std::memcmp(data, kMagic, kMagicSize) != 0) {
    const bool looks_like_npy = available > 0 && data[0] == 0x93 &&
                                std::memcmp(data, kMagic, std::min(available, kMagicSize)) == 0;
    throw core::FileError(name, looks_like_npy ? "truncated .npy file (" + std::to_string(file_size) + " bytes)"
                                               : "not a .npy file (missing the \\x93NUMPY magic)");
  }
  if (available < kMagicSize + 2) throw core::FileError(name, "truncated .npy header");
  const int major = data[6];
  const int minor = data[7];
  std::size_t length_bytes = 0;
  if (major == 1) length_bytes = 2;
  else if (major == 2 || major == 3) length_bytes = 4;  // 3.0 only changes the header encoding to UTF-8
  else {
    throw core::FileError(name, "unsupported .npy format version " + std::to_string(major) + "." +
                                    std::to_string(minor));
  }
  if (available < kMagicSize + 2 + length_bytes) throw core::FileError(name, "truncated .npy header");
  std::size_t header_len = 0;
  read_le_length(data + kMagicSize + 2, length_bytes, header_len);
  const std::size_t header_start = kMagicSize + 2 + length_bytes;
  if (header_len > file_size - header_start) {
    throw core::FileError(name, "truncated .npy header (declares " + std::to_string(header_len) + " bytes, " +
                                    std::to_string(file_size - header_start) + " left)");
  }
  return header_start + header_len;
}

NpyHeader parse_npy_header(const std::uint8_t* data, std::size_t header_size, std::size_t file_size,
                           const std::string& name) {
  const std::size_t header_start = kMagicSize + 2 + (data[6] == 1 ? 2 : 4);
  std::string descr;
  NpyHeader header;
  const char* text = reinterpret_cast<const char*>(data + header_start);
  HeaderParser(text, text + (header_size - header_start), name).parse(descr, header.fortran_order, header.shape);
  header.dtype = dtype_from_descr(descr, name);
  header.header_size = header_size;
  std::int64_t numel = 0;
  try {
    numel = checked_numel(header.shape);
  } catch (const core::Error& e) {
    throw core::FileError(name, std::string("malformed .npy header: ") + e.what());
  }
  const std::size_t item = dtype_size(header.dtype);
  const std::size_t available = file_size - header_size;
  if (static_cast<std::uint64_t>(numel) > available / item) {
    throw core::FileError(name, "truncated .npy data: " + dtype_name(header.dtype) + " " + shape_text(header.shape) +
                                    " needs " + std::to_string(static_cast<std::uint64_t>(numel)) + " x " +
                                    std::to_string(item) + " bytes, file has " + std::to_string(available));
  }
  header.data_size = static_cast<std::size_t>(numel) * item;
  if (header.data_size != available) {
    throw core::FileError(name, std::to_string(available - header.data_size) +
                                    " unexpected bytes after the .npy data");
  }
  return header;
}

void fortran_to_c_order(NpyArray& array) {
  if (array.shape.size() < 2 || array.bytes.empty()) return;
  const std::vector<std::uint8_t> source = std::move(array.bytes);
  array.bytes.assign(source.size(), 0);
  switch (dtype_size(array.dtype)) {
    case 1: fortran_to_c<std::uint8_t>(source.data(), array.bytes.data(), array.shape); break;
    case 4: fortran_to_c<std::uint32_t>(source.data(), array.bytes.data(), array.shape); break;
    default: fortran_to_c<std::uint64_t>(source.data(), array.bytes.data(), array.shape); break;
  }
}

}  // namespace detail

NpyArray parse_npy(const std::uint8_t* data, std::size_t size, const std::string& name) {
  const std::size_t header_size =
      detail::npy_header_size(data, std::min(size, detail::kNpyPreambleSize), size, name);
  detail::NpyHeader header = detail::parse_npy_header(data, header_size, size, name);
  NpyArray array;
  array.dtype = header.dtype;
  array.shape = std::move(header.shape);
  array.bytes.assign(data + header_size, data + header_size + header.data_size);
  if (header.fortran_order) detail::fortran_to_c_order(array);
  return array;
}

namespace {
std::string descr_of(DType dtype) {
  switch (dtype) {
    case DType::kBool: return "|b1";
    case DType::kUInt8: return "|u1";
    case DType::kInt32: return "<i4";
    case DType::kInt64: return "<i8";
    case DType::kFloat32: return "<f4";
    case DType::kFloat64: return "<f8";
  }
  return "";
}
}  // namespace

std::vector<std::uint8_t> serialize_npy(const NpyArray& array) {
  const std::size_t nbytes = element_count(array) * dtype_size(array.dtype);
  std::string header = "{'descr': '" + descr_of(array.dtype) + "', 'fortran_order': False, 'shape': (";
  for (std::size_t i = 0; i < array.shape.size(); ++i) {
    if (i > 0) header += ", ";
    header += std::to_string(array.shape[i]);
  }
  if (array.shape.size() == 1) header += ",";
  header += "), }";
  // Pad with spaces and end with '\n' so the data starts on a 64-byte boundary.
  std::size_t prefix = kMagicSize + 2 + 2;
  int major = 1;
  std::size_t padded = header.size() + 1 + (kAlign - (prefix + header.size() + 1) % kAlign) % kAlign;
  if (padded > 65535) {
    major = 2;
    prefix = kMagicSize + 2 + 4;
    padded = header.size() + 1 + (kAlign - (prefix + header.size() + 1) % kAlign) % kAlign;
  }
  header.resize(padded - 1, ' ');
  header += '\n';

  std::vector<std::uint8_t> out(prefix + header.size() + nbytes);
  std::memcpy(out.data(), kMagic, kMagicSize);
  out[kMagicSize] = static_cast<std::uint8_t>(major);
  out[kMagicSize + 1] = 0;
  for (std::size_t i = 0; i < prefix - kMagicSize - 2; ++i) {
    out[kMagicSize + 2 + i] = static_cast<std::uint8_t>(padded >> (8 * i));
  }
  std::memcpy(out.data() + prefix, header.data(), header.size());
  if (nbytes > 0) std::memcpy(out.data() + prefix + header.size(), array.bytes.data(), nbytes);
  return out;
}

NpyArray read_npy(const std::string& path) {
  const detail::FileBuffer bytes = detail::read_file_buffer(path);
  return parse_npy(bytes.data.get(), bytes.size, path);
}

void write_npy(const std::string& path, const NpyArray& array) {
  std::vector<std::uint8_t> bytes;
  try {
    bytes = serialize_npy(array);
  } catch (const core::FileError&) {
    throw;
  } catch (const core::Error& e) {
    throw core::FileError(path, e.what());
  }
  write_file_atomically(path, bytes);
}

}  // namespace sceneflow::io
