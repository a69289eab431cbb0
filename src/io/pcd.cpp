#include "sceneflow/io/pcd.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <set>

#include "finite_rows.hpp"
#include "scalar_column.hpp"
#include "file_buffer.hpp"
#include "sceneflow/core/error.hpp"
#include "sceneflow/io/atomic_file.hpp"
#include "text_scanner.hpp"

namespace sceneflow::io {

namespace {

using detail::ScalarType;

struct PcdField {
  std::string name;
  std::size_t size = 4;
  char type = 'F';
  std::size_t count = 1;
  ScalarType scalar = ScalarType::kFloat32;
};

enum class PcdData { kAscii, kBinary };

struct PcdHeader {
  std::vector<PcdField> fields;
  std::uint64_t points = 0;
  PcdData data = PcdData::kBinary;
  std::size_t data_offset = 0;
};

bool scalar_type(char type, std::size_t size, ScalarType& out) {
  if (type == 'F' && size == 4) out = ScalarType::kFloat32;
  else if (type == 'F' && size == 8) out = ScalarType::kFloat64;
  else if (type == 'I' && size == 1) out = ScalarType::kInt8;
  else if (type == 'I' && size == 2) out = ScalarType::kInt16;
  else if (type == 'I' && size == 4) out = ScalarType::kInt32;
  else if (type == 'I' && size == 8) out = ScalarType::kInt64;
  else if (type == 'U' && size == 1) out = ScalarType::kUInt8;
  else if (type == 'U' && size == 2) out = ScalarType::kUInt16;
  else if (type == 'U' && size == 4) out = ScalarType::kUInt32;
  else if (type == 'U' && size == 8) out = ScalarType::kUInt64;
  else return false;
  return true;
}

std::uint64_t parse_count(std::string_view word, const std::string& path, const char* key) {
  std::uint64_t value = 0;
  if (!detail::parse_uint64(word, value)) {
    throw core::FileError(path, std::string("malformed PCD ") + key + " value '" + detail::printable(word) + "'");
  }
  return value;
}

PcdHeader parse_header(const std::uint8_t* data, std::size_t size, const std::string& path) {
  detail::TextScanner scanner(data, size);
  PcdHeader header;
  std::vector<std::string_view> words;
  std::vector<std::string_view> names, sizes, types, counts;
  bool have_fields = false, have_size = false, have_type = false, have_count = false;
  bool have_width = false, have_height = false, have_points = false, have_data = false;
  std::uint64_t width = 0, height = 1;
  std::string_view line;
  std::size_t line_number = 0;
  while (!have_data) {
    if (!scanner.next_line(line)) {
      throw core::FileError(path, line_number == 0 ? "empty file, not a PCD file"
                                                   : "truncated PCD header (no DATA line)");
    }
    ++line_number;
    detail::split_words(line, words);
    if (words.empty() || words[0][0] == '#') continue;
    const std::string_view key = words[0];
    auto values = [&]() { return std::vector<std::string_view>(words.begin() + 1, words.end()); };
    if (key == "VERSION") {
      // 0.7 is current; older headers share the keys this reader needs.
    } else if (key == "FIELDS" || key == "COLUMNS") {
      names = values();
      have_fields = true;
    } else if (key == "SIZE") {
      sizes = values();
      have_size = true;
    } else if (key == "TYPE") {
      types = values();
      have_type = true;
    } else if (key == "COUNT") {
      counts = values();
      have_count = true;
    } else if (key == "WIDTH") {
      if (words.size() != 2) throw core::FileError(path, "malformed PCD WIDTH line");
      width = parse_count(words[1], path, "WIDTH");
      have_width = true;
    } else if (key == "HEIGHT") {
      if (words.size() != 2) throw core::FileError(path, "malformed PCD HEIGHT line");
      height = parse_count(words[1], path, "HEIGHT");
      have_height = true;
    } else if (key == "VIEWPOINT") {
      // The sensor pose; points are read as stored, in the file's frame.
    } else if (key == "POINTS") {
      if (words.size() != 2) throw core::FileError(path, "malformed PCD POINTS line");
      header.points = parse_count(words[1], path, "POINTS");
      have_points = true;
    } else if (key == "DATA") {
      if (words.size() != 2) throw core::FileError(path, "malformed PCD DATA line");
      if (words[1] == "ascii") header.data = PcdData::kAscii;
      else if (words[1] == "binary") header.data = PcdData::kBinary;
      else if (words[1] == "binary_compressed") {
        throw core::FileError(path, "PCD DATA binary_compressed is not supported (save the cloud as binary or ascii)");
      } else {
        throw core::FileError(path, "unknown PCD DATA format '" + detail::printable(words[1]) + "'");
      }
      have_data = true;
    } else {
      throw core::FileError(path, line_number == 1 ? "not a PCD file (unknown first line '" +
                                                         detail::printable(line) + "')"
                                                   : "unknown PCD header line '" + detail::printable(line) + "'");
    }
  }
  header.data_offset = scanner.position();
  if (!have_fields) throw core::FileError(path, "PCD header has no FIELDS line");
  if (!have_size) throw core::FileError(path, "PCD header has no SIZE line");
  if (!have_type) throw core::FileError(path, "PCD header has no TYPE line");
  auto check_length = [&](const std::vector<std::string_view>& list, const char* key) {
    if (list.size() != names.size()) {
      throw core::FileError(path, std::string("PCD ") + key + " lists " + std::to_string(list.size()) +
                                      " values but FIELDS names " + std::to_string(names.size()));
    }
  };
  check_length(sizes, "SIZE");
  check_length(types, "TYPE");
  if (have_count) check_length(counts, "COUNT");
  std::set<std::string> seen;
  for (std::size_t i = 0; i < names.size(); ++i) {
    PcdField field;
    field.name = std::string(names[i]);
    if (field.name != "_" && !seen.insert(field.name).second) {
      throw core::FileError(path, "PCD field '" + detail::printable(field.name) + "' appears twice");
    }
    field.size = static_cast<std::size_t>(std::min<std::uint64_t>(parse_count(sizes[i], path, "SIZE"), 64));
    if (types[i].size() != 1 || !scalar_type(types[i][0], field.size, field.scalar)) {
      throw core::FileError(path, "PCD field '" + detail::printable(field.name) + "' has unsupported TYPE " +
                                      detail::printable(types[i]) + " with SIZE " + detail::printable(sizes[i]));
    }
    field.type = types[i][0];
    if (have_count) {
      const std::uint64_t count = parse_count(counts[i], path, "COUNT");
      if (count == 0 || count > 4096) {
        throw core::FileError(path, "PCD field '" + detail::printable(field.name) + "' has COUNT " +
                                        std::to_string(count) + " (expected 1..4096)");
      }
      field.count = static_cast<std::size_t>(count);
    }
    header.fields.push_back(field);
  }
  if (have_width && have_height) {
    if (height != 0 && width > std::numeric_limits<std::uint64_t>::max() / height) {
      throw core::FileError(path, "PCD WIDTH x HEIGHT overflows");
    }
    if (have_points && header.points != width * height) {
      throw core::FileError(path, "PCD POINTS is " + std::to_string(header.points) + " but WIDTH x HEIGHT is " +
                                      std::to_string(width) + " x " + std::to_string(height));
    }
    if (!have_points) header.points = width * height;
  } else if (!have_points) {
    if (!have_width) throw core::FileError(path, "PCD header has neither POINTS nor WIDTH");
    header.points = width * height;
  }
  return header;
}

/// Where one stored scalar goes.
struct Slot {
  ScalarType scalar;
  std::size_t offset;      // byte offset inside a binary record
  float* out = nullptr;    // nullptr: skipped
  std::size_t out_stride = 1;
  std::uint32_t* packed = nullptr;  // packed rgb/rgba: raw bits
};

}  // namespace

core::PointCloud parse_pcd(const std::uint8_t* data, std::size_t size, const std::string& path,
                           const ReadOptions& o) {
  const PcdHeader header = parse_header(data, size, path);
  int xyz_field[3] = {-1, -1, -1};
  int packed_field = -1;
  std::size_t record = 0;
  std::size_t scalars = 0;
  for (std::size_t i = 0; i < header.fields.size(); ++i) {
    const PcdField& field = header.fields[i];
    record += field.size * field.count;
    scalars += field.count;
    for (int axis = 0; axis < 3; ++axis) {
      if (field.name == std::string(1, static_cast<char>('x' + axis))) {
        if (field.count != 1) throw core::FileError(path, "PCD field '" + field.name + "' has COUNT > 1");
        xyz_field[axis] = static_cast<int>(i);
      }
    }
    if ((field.name == "rgb" || field.name == "rgba") && field.size == 4 && field.count == 1) {
      if (packed_field >= 0) throw core::FileError(path, "PCD file has both 'rgb' and 'rgba' fields");
      packed_field = static_cast<int>(i);
    }
  }
  for (int axis = 0; axis < 3; ++axis) {
    if (xyz_field[axis] < 0) {
      throw core::FileError(path, std::string("PCD file has no field '") + static_cast<char>('x' + axis) + "'");
    }
  }
  if (header.points == 0) throw core::FileError(path, "the PCD cloud is empty (0 points)");
  const std::size_t remaining = size - header.data_offset;
  // Every stored scalar takes at least one byte, so this bounds the work
  // and memory a header can ask for before any allocation.
  if (scalars > remaining) {
    throw core::FileError(path, "truncated PCD data: one point has " + std::to_string(scalars) +
                                    " values but only " + std::to_string(remaining) + " bytes follow the header");
  }
  const std::size_t min_bytes = header.data == PcdData::kAscii ? 2 * scalars - 1 : record;
  if (header.points > remaining / min_bytes + (header.data == PcdData::kAscii ? 1 : 0)) {
    throw core::FileError(path, "truncated PCD data: " + std::to_string(header.points) + " points declared but only " +
                                    std::to_string(remaining) + " bytes follow the header");
  }
  const auto n = static_cast<std::size_t>(header.points);

  core::PointCloud cloud;
  cloud.xyz.resize(static_cast<Eigen::Index>(n), 3);
  std::vector<std::uint32_t> packed;
  std::vector<Slot> slots;
  std::size_t offset = 0;
  for (std::size_t i = 0; i < header.fields.size(); ++i) {
    const PcdField& field = header.fields[i];
    for (std::size_t c = 0; c < field.count; ++c) {
      Slot slot{field.scalar, offset};
      offset += field.size;
      const int axis = static_cast<int>(std::find(xyz_field, xyz_field + 3, static_cast<int>(i)) - xyz_field);
      if (axis < 3) {
        slot.out = cloud.xyz.data() + axis;
        slot.out_stride = 3;
      } else if (static_cast<int>(i) == packed_field) {
        packed.resize(n);
        slot.packed = packed.data();
      } else if (field.name != "_") {
        const std::string name = field.count == 1 ? field.name : field.name + "_" + std::to_string(c);
        if (cloud.fields.count(name) > 0) throw core::FileError(path, "PCD field '" + name + "' appears twice");
        std::vector<float>& values = cloud.fields[name];
        values.resize(n);
        slot.out = values.data();
      }
      slots.push_back(slot);
    }
  }

  if (header.data == PcdData::kBinary) {
    const std::uint8_t* base = data + header.data_offset;
    for (const Slot& slot : slots) {
      if (slot.out != nullptr) {
        detail::decode_column(slot.scalar, base + slot.offset, n, record, slot.out, slot.out_stride);
      } else if (slot.packed != nullptr) {
        for (std::size_t p = 0; p < n; ++p) std::memcpy(slot.packed + p, base + p * record + slot.offset, 4);
      }
    }
  } else {
    detail::TextScanner scanner(data + header.data_offset, remaining);
    std::string_view token;
    for (std::size_t p = 0; p < n; ++p) {
      for (std::size_t s = 0; s < slots.size(); ++s) {
        const Slot& slot = slots[s];
        if (!scanner.next_token(token)) {
          throw core::FileError(path, "truncated PCD data: point " + std::to_string(p) + " has " + std::to_string(s) +
                                          " of " + std::to_string(slots.size()) + " values");
        }
        if (slot.packed != nullptr) {
          // PCL prints a packed rgb float as a decimal float; its bits are the colour.
          double value = 0;
          bool ok = detail::parse_scalar(slot.scalar, token, value);
          if (ok && detail::is_float_type(slot.scalar)) {
            const float bits_holder = static_cast<float>(value);
            std::memcpy(slot.packed + p, &bits_holder, 4);
          } else if (ok) {
            slot.packed[p] = static_cast<std::uint32_t>(static_cast<std::int64_t>(value));
          } else {
            throw core::FileError(path, "bad value '" + detail::printable(token) + "' in point " + std::to_string(p));
          }
          continue;
        }
        double value = 0;
        if (!detail::parse_scalar(slot.scalar, token, value)) {
          throw core::FileError(path, "bad value '" + detail::printable(token) + "' in point " + std::to_string(p));
        }
        if (slot.out != nullptr) slot.out[p * slot.out_stride] = static_cast<float>(value);
      }
    }
  }
  if (!packed.empty()) {
    for (const char* channel : {"red", "green", "blue"}) {
      if (cloud.fields.count(channel) > 0) {
        throw core::FileError(path, std::string("PCD file has both a packed colour field and a '") + channel + "' field");
      }
    }
    std::vector<float>& red = cloud.fields["red"];
    std::vector<float>& green = cloud.fields["green"];
    std::vector<float>& blue = cloud.fields["blue"];
    red.resize(n), green.resize(n), blue.resize(n);
    for (std::size_t p = 0; p < n; ++p) {
      red[p] = static_cast<float>((packed[p] >> 16) & 0xff);
      green[p] = static_cast<float>((packed[p] >> 8) & 0xff);
      blue[p] = static_cast<float>(packed[p] & 0xff);
    }
  }
  return detail::finish_cloud(std::move(cloud), path, "the PCD cloud", o);
}

core::PointCloud read_pcd(const std::string& path, const ReadOptions& o) {
  const detail::FileBuffer bytes = detail::read_file_buffer(path);
  return parse_pcd(bytes.data.get(), bytes.size, path, o);
}

namespace {

std::uint32_t channel(float v) {
  if (!(v > 0.0f)) return 0;
  if (v >= 255.0f) return 255;
  return static_cast<std::uint32_t>(std::lround(v));
}

void append_float(std::string& out, float v) {
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, v);  // shortest exact round trip
  out.append(buffer, result.ptr);
}

}  // namespace

std::vector<std::uint8_t> serialize_pcd(const core::PointCloud& c, PcdFormat f) {
  const std::size_t n = static_cast<std::size_t>(c.size());
  const bool pack_rgb = c.fields.count("red") && c.fields.count("green") && c.fields.count("blue");
  std::vector<std::string> names{"x", "y", "z"};
  std::vector<const std::vector<float>*> columns;
  for (const auto& [name, values] : c.fields) {
    if (name.empty() || name == "x" || name == "y" || name == "z" || name == "_" || name == "rgb" ||
        name == "rgba" || std::any_of(name.begin(), name.end(), [](char ch) { return ch <= ' ' || ch == 127; })) {
      throw core::Error("field name '" + detail::printable(name) + "' cannot be written as a PCD field");
    }
    if (values.size() != n) {
      throw core::Error("field '" + name + "' has " + std::to_string(values.size()) + " values but the cloud has " +
                        std::to_string(n) + " points");
    }
    if (pack_rgb && (name == "red" || name == "green" || name == "blue")) continue;
    names.push_back(name);
    columns.push_back(&values);
  }
  if (pack_rgb) names.push_back("rgb");
  std::vector<std::uint32_t> rgb;
  if (pack_rgb) {
    const auto& r = c.fields.at("red");
    const auto& g = c.fields.at("green");
    const auto& b = c.fields.at("blue");
    rgb.resize(n);
    for (std::size_t i = 0; i < n; ++i) rgb[i] = (channel(r[i]) << 16) | (channel(g[i]) << 8) | channel(b[i]);
  }

  std::string header = "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS";
  for (const std::string& name : names) header += " " + name;
  header += "\nSIZE";
  for (std::size_t i = 0; i < names.size(); ++i) header += " 4";
  header += "\nTYPE";
  for (std::size_t i = 0; i < names.size(); ++i) header += " F";
  header += "\nCOUNT";
  for (std::size_t i = 0; i < names.size(); ++i) header += " 1";
  header += "\nWIDTH " + std::to_string(n) + "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " + std::to_string(n) +
            "\nDATA " + (f == PcdFormat::kAscii ? "ascii" : "binary") + "\n";

  std::vector<std::uint8_t> out(header.begin(), header.end());
  const float* xyz = c.xyz.data();
  const std::size_t record = names.size() * 4;
  if (f == PcdFormat::kBinary) {
    out.resize(header.size() + n * record);
    std::uint8_t* p = out.data() + header.size();
    for (std::size_t i = 0; i < n; ++i) {
      std::memcpy(p, xyz + 3 * i, 12);
      p += 12;
      for (const auto* column : columns) {
        std::memcpy(p, column->data() + i, 4);
        p += 4;
      }
      if (pack_rgb) {
        std::memcpy(p, rgb.data() + i, 4);
        p += 4;
      }
    }
    return out;
  }
  std::string text;
  text.reserve(n * names.size() * 12);
  for (std::size_t i = 0; i < n; ++i) {
    append_float(text, xyz[3 * i]);
    text += ' ';
    append_float(text, xyz[3 * i + 1]);
    text += ' ';
    append_float(text, xyz[3 * i + 2]);
    for (const auto* column : columns) {
      text += ' ';
      append_float(text, (*column)[i]);
    }
    if (pack_rgb) {
      float as_float;
      std::memcpy(&as_float, rgb.data() + i, 4);
      text += ' ';
      append_float(text, as_float);
    }
    text += '\n';
  }
  out.insert(out.end(), text.begin(), text.end());
  return out;
}

void write_pcd(const std::string& path, const core::PointCloud& c, PcdFormat f) {
  std::vector<std::uint8_t> bytes;
  try {
    bytes = serialize_pcd(c, f);
  } catch (const core::Error& e) {
    throw core::FileError(path, std::string("cannot write: ") + e.what());
  }
  write_file_atomically(path, bytes);
}

}  // namespace sceneflow::io
