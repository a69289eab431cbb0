#include "sceneflow/io/ply.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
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

struct PlyProperty {
  std::string name;
  ScalarType type = ScalarType::kFloat32;
  bool is_list = false;
  ScalarType count_type = ScalarType::kUInt8;  // list properties only
};

struct PlyElement {
  std::string name;
  std::int64_t count = 0;
  std::vector<PlyProperty> properties;
};

bool ply_type(std::string_view word, ScalarType& type) {
  static const std::pair<const char*, ScalarType> kTypes[] = {
      {"char", ScalarType::kInt8},     {"int8", ScalarType::kInt8},       {"uchar", ScalarType::kUInt8},
      {"uint8", ScalarType::kUInt8},   {"short", ScalarType::kInt16},     {"int16", ScalarType::kInt16},
      {"ushort", ScalarType::kUInt16}, {"uint16", ScalarType::kUInt16},   {"int", ScalarType::kInt32},
      {"int32", ScalarType::kInt32},   {"uint", ScalarType::kUInt32},     {"uint32", ScalarType::kUInt32},
      {"float", ScalarType::kFloat32}, {"float32", ScalarType::kFloat32}, {"double", ScalarType::kFloat64},
      {"float64", ScalarType::kFloat64}};
  for (const auto& [name, t] : kTypes) {
    if (word == name) {
      type = t;
      return true;
    }
  }
  return false;
}

struct PlyHeader {
  bool ascii = false;
  std::vector<PlyElement> elements;
  std::size_t data_offset = 0;
};

PlyHeader parse_header(const std::uint8_t* data, std::size_t size, const std::string& path) {
  detail::TextScanner scanner(data, size);
  std::string_view line;
  if (!scanner.next_line(line) || line != "ply") {
    throw core::FileError(path, "not a PLY file (first line is not 'ply')");
  }
  PlyHeader header;
  bool have_format = false;
  std::vector<std::string_view> words;
  for (;;) {
    if (!scanner.next_line(line)) throw core::FileError(path, "truncated PLY header (no 'end_header' line)");
    detail::split_words(line, words);
    if (words.empty()) continue;
    const std::string_view key = words[0];
    if (key == "end_header") break;
    if (key == "comment" || key == "obj_info") continue;
    if (key == "format") {
      if (words.size() != 3) throw core::FileError(path, "malformed PLY format line '" + detail::printable(line) + "'");
      if (words[1] == "ascii") header.ascii = true;
      else if (words[1] == "binary_little_endian") header.ascii = false;
      else if (words[1] == "binary_big_endian") throw core::FileError(path, "binary_big_endian PLY is not supported");
      else throw core::FileError(path, "unknown PLY format '" + detail::printable(words[1]) + "'");
      if (words[2] != "1.0") throw core::FileError(path, "unsupported PLY version '" + detail::printable(words[2]) + "'");
      have_format = true;
    } else if (key == "element") {
      std::int64_t count = 0;
      if (words.size() != 3 || !detail::parse_int64(words[2], count) || count < 0) {
        throw core::FileError(path, "malformed PLY element line '" + detail::printable(line) + "'");
      }
      header.elements.push_back(PlyElement{std::string(words[1]), count, {}});
    } else if (key == "property") {
      if (header.elements.empty()) throw core::FileError(path, "PLY property before any element");
      PlyProperty property;
      bool ok = false;
      if (words.size() == 5 && words[1] == "list") {
        property.is_list = true;
        ok = ply_type(words[2], property.count_type) && ply_type(words[3], property.type) &&
             !detail::is_float_type(property.count_type);
        property.name = std::string(words[4]);
      } else if (words.size() == 3) {
        ok = ply_type(words[1], property.type);
        property.name = std::string(words[2]);
      }
      if (!ok) throw core::FileError(path, "malformed PLY property line '" + detail::printable(line) + "'");
      header.elements.back().properties.push_back(std::move(property));
    } else {
      throw core::FileError(path, "unknown PLY header line '" + detail::printable(line) + "'");
    }
  }
  if (!have_format) throw core::FileError(path, "PLY header has no 'format' line");
  header.data_offset = scanner.position();
  return header;
}

/// Where each vertex property goes: xyz column 0..2, field index, or nowhere.
struct Target {
  float* out = nullptr;
  std::size_t out_stride = 1;
};

/// Skips `element` in binary data, or decodes it when `targets` is given.
std::size_t walk_binary_rows(const PlyElement& element, const std::uint8_t* data, std::size_t size, std::size_t pos,
                             const std::string& path, const std::vector<Target>* targets) {
  if (element.properties.empty()) return pos;  // rows without properties take no bytes
  for (std::int64_t row = 0; row < element.count; ++row) {
    for (std::size_t k = 0; k < element.properties.size(); ++k) {
      const PlyProperty& property = element.properties[k];
      if (property.is_list) {
        const std::size_t count_size = detail::scalar_size(property.count_type);
        if (size - pos < count_size) throw core::FileError(path, "truncated PLY data in element '" + element.name + "'");
        const double count = detail::load_scalar(property.count_type, data + pos);
        pos += count_size;
        const std::size_t item = detail::scalar_size(property.type);
        if (count < 0 || count > static_cast<double>((size - pos) / item)) {
          throw core::FileError(path, "truncated PLY data in element '" + element.name + "' (list '" +
                                          property.name + "' of row " + std::to_string(row) + ")");
        }
        pos += static_cast<std::size_t>(count) * item;
      } else {
        const std::size_t item = detail::scalar_size(property.type);
        if (size - pos < item) {
          throw core::FileError(path, "truncated PLY data in element '" + element.name + "' at row " +
                                          std::to_string(row));
        }
        if (targets != nullptr && (*targets)[k].out != nullptr) {
          const Target& t = (*targets)[k];
          t.out[static_cast<std::size_t>(row) * t.out_stride] =
              static_cast<float>(detail::load_scalar(property.type, data + pos));
        }
        pos += item;
      }
    }
  }
  return pos;
}

void walk_ascii_rows(const PlyElement& element, detail::TextScanner& scanner, const std::string& path,
                     const std::vector<Target>* targets) {
  if (element.properties.empty()) return;  // rows without properties take no text
  std::string_view token;
  for (std::int64_t row = 0; row < element.count; ++row) {
    for (std::size_t k = 0; k < element.properties.size(); ++k) {
      const PlyProperty& property = element.properties[k];
      auto next = [&]() {
        if (!scanner.next_token(token)) {
          throw core::FileError(path, "truncated PLY data: element '" + element.name + "' row " +
                                          std::to_string(row) + " has too few values");
        }
      };
      next();
      double value = 0.0;
      if (property.is_list) {
        if (!detail::parse_scalar(property.count_type, token, value) || value < 0) {
          throw core::FileError(path, "bad list length '" + detail::printable(token) + "' in element '" +
                                          element.name + "' row " + std::to_string(row));
        }
        if (value > static_cast<double>(scanner.remaining())) {
          throw core::FileError(path, "truncated PLY data: list '" + property.name + "' of row " +
                                          std::to_string(row) + " is longer than the file");
        }
        for (std::int64_t i = 0; i < static_cast<std::int64_t>(value); ++i) next();
        continue;
      }
      if (targets != nullptr && (*targets)[k].out != nullptr) {
        if (!detail::parse_scalar(property.type, token, value)) {
          throw core::FileError(path, "bad value '" + detail::printable(token) + "' for property '" + property.name +
                                          "' in row " + std::to_string(row) + " of element '" + element.name + "'");
        }
        const Target& t = (*targets)[k];
        t.out[static_cast<std::size_t>(row) * t.out_stride] = static_cast<float>(value);
      }
    }
  }
}

}  // namespace

core::PointCloud parse_ply(const std::uint8_t* data, std::size_t size, const std::string& path,
                           const ReadOptions& o) {
  const PlyHeader header = parse_header(data, size, path);
  const auto vertex_it = std::find_if(header.elements.begin(), header.elements.end(),
                                      [](const PlyElement& e) { return e.name == "vertex"; });
  if (vertex_it == header.elements.end()) throw core::FileError(path, "PLY file has no 'vertex' element");
  const PlyElement& vertex = *vertex_it;

  int xyz_index[3] = {-1, -1, -1};
  std::set<std::string> seen;
  bool all_scalar = true;
  std::size_t stride = 0;            // bytes per vertex when all properties are scalars
  std::size_t min_binary_bytes = 0;  // fewest bytes a binary vertex can take
  for (std::size_t k = 0; k < vertex.properties.size(); ++k) {
    const PlyProperty& property = vertex.properties[k];
    if (!seen.insert(property.name).second) {
      throw core::FileError(path, "vertex property '" + property.name + "' appears twice");
    }
    all_scalar = all_scalar && !property.is_list;
    stride += detail::scalar_size(property.type);
    min_binary_bytes += detail::scalar_size(property.is_list ? property.count_type : property.type);
    for (int axis = 0; axis < 3; ++axis) {
      if (property.name == std::string(1, static_cast<char>('x' + axis))) {
        if (property.is_list) throw core::FileError(path, "vertex property '" + property.name + "' is a list");
        xyz_index[axis] = static_cast<int>(k);
      }
    }
  }
  for (int axis = 0; axis < 3; ++axis) {
    if (xyz_index[axis] < 0) {
      throw core::FileError(path, std::string("PLY vertex element has no property '") +
                                      static_cast<char>('x' + axis) + "'");
    }
  }
  if (vertex.count == 0) throw core::FileError(path, "the vertex element is empty (0 points)");

  // Bound the allocation by what the file can hold before trusting the count.
  const std::size_t remaining = size - header.data_offset;
  const std::size_t scalars = std::max<std::size_t>(vertex.properties.size(), 1);
  const std::size_t min_bytes_per_vertex = header.ascii ? 2 * scalars - 1 : std::max<std::size_t>(min_binary_bytes, 1);
  if (static_cast<std::uint64_t>(vertex.count) > remaining / min_bytes_per_vertex + 1) {
    throw core::FileError(path, "truncated PLY data: " + std::to_string(vertex.count) +
                                    " vertices declared but only " + std::to_string(remaining) +
                                    " bytes follow the header");
  }
  const auto n = static_cast<std::size_t>(vertex.count);
  core::PointCloud cloud;
  cloud.xyz.resize(static_cast<Eigen::Index>(n), 3);
  std::vector<Target> targets(vertex.properties.size());
  for (std::size_t k = 0; k < vertex.properties.size(); ++k) {
    const PlyProperty& property = vertex.properties[k];
    if (property.is_list) continue;
    const int axis = static_cast<int>(std::find(xyz_index, xyz_index + 3, static_cast<int>(k)) - xyz_index);
    if (axis < 3) {
      targets[k] = Target{cloud.xyz.data() + axis, 3};
    } else {
      std::vector<float>& field = cloud.fields[property.name];
      field.resize(n);
      targets[k] = Target{field.data(), 1};
    }
  }

  if (header.ascii) {
    detail::TextScanner scanner(data + header.data_offset, remaining);
    for (const PlyElement& element : header.elements) {
      if (&element == &vertex) {
        walk_ascii_rows(element, scanner, path, &targets);
        break;
      }
      walk_ascii_rows(element, scanner, path, nullptr);
    }
  } else {
    std::size_t pos = header.data_offset;
    for (const PlyElement& element : header.elements) {
      if (&element == &vertex) break;
      pos = walk_binary_rows(element, data, size, pos, path, nullptr);
    }
    if (all_scalar) {
      if (static_cast<std::uint64_t>(n) > (size - pos) / std::max<std::size_t>(stride, 1)) {
        throw core::FileError(path, "truncated PLY data: " + std::to_string(n) + " vertices of " +
                                        std::to_string(stride) + " bytes need " + std::to_string(n * stride) +
                                        " bytes, " + std::to_string(size - pos) + " left");
      }
      std::size_t offset = 0;
      for (std::size_t k = 0; k < vertex.properties.size(); ++k) {
        const PlyProperty& property = vertex.properties[k];
        if (targets[k].out != nullptr) {
          detail::decode_column(property.type, data + pos + offset, n, stride, targets[k].out, targets[k].out_stride);
        }
        offset += detail::scalar_size(property.type);
      }
    } else {
      walk_binary_rows(vertex, data, size, pos, path, &targets);
    }
  }
  return detail::finish_cloud(std::move(cloud), path, "the vertex element", o);
}

core::PointCloud read_ply(const std::string& path, const ReadOptions& o) {
  const detail::FileBuffer bytes = detail::read_file_buffer(path);
  return parse_ply(bytes.data.get(), bytes.size, path, o);
}

namespace {

bool is_colour_channel(const std::string& name) { return name == "red" || name == "green" || name == "blue"; }

std::uint8_t to_uchar(float v) {
  if (!(v > 0.0f)) return 0;  // also NaN
  if (v >= 255.0f) return 255;
  return static_cast<std::uint8_t>(std::lround(v));
}

void append_float(std::string& out, float v) {
  char buffer[32];
  // Shortest text that reads back to the same float.
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, v);
  out.append(buffer, result.ptr);
}

}  // namespace

std::vector<std::uint8_t> serialize_ply(const core::PointCloud& c, PlyFormat f) {
  const std::size_t n = static_cast<std::size_t>(c.size());
  std::vector<const std::vector<float>*> fields;
  std::vector<bool> as_uchar;
  std::string header = "ply\nformat ";
  header += f == PlyFormat::kAscii ? "ascii 1.0\n" : "binary_little_endian 1.0\n";
  header += "comment written by sceneflow\nelement vertex " + std::to_string(n) +
            "\nproperty float x\nproperty float y\nproperty float z\n";
  std::size_t stride = 3 * sizeof(float);
  for (const auto& [name, values] : c.fields) {
    if (name.empty() || name == "x" || name == "y" || name == "z" ||
        std::any_of(name.begin(), name.end(), [](char ch) { return ch <= ' ' || ch == 127; })) {
      throw core::Error("field name '" + detail::printable(name) + "' cannot be a PLY property name");
    }
    if (values.size() != n) {
      throw core::Error("field '" + name + "' has " + std::to_string(values.size()) + " values but the cloud has " +
                        std::to_string(n) + " points");
    }
    fields.push_back(&values);
    as_uchar.push_back(is_colour_channel(name));
    header += as_uchar.back() ? "property uchar " : "property float ";
    header += name + "\n";
    stride += as_uchar.back() ? 1 : sizeof(float);
  }
  header += "end_header\n";

  std::vector<std::uint8_t> out(header.begin(), header.end());
  const float* xyz = c.xyz.data();
  if (f == PlyFormat::kBinaryLittleEndian) {
    out.resize(header.size() + n * stride);
    std::uint8_t* p = out.data() + header.size();
    for (std::size_t i = 0; i < n; ++i) {
      std::memcpy(p, xyz + 3 * i, 3 * sizeof(float));
      p += 3 * sizeof(float);
      for (std::size_t k = 0; k < fields.size(); ++k) {
        const float v = (*fields[k])[i];
        if (as_uchar[k]) {
          *p++ = to_uchar(v);
        } else {
          std::memcpy(p, &v, sizeof v);
          p += sizeof v;
        }
      }
    }
    return out;
  }
  std::string text;
  text.reserve(n * (3 + fields.size()) * 12);
  for (std::size_t i = 0; i < n; ++i) {
    for (int axis = 0; axis < 3; ++axis) {
      if (axis > 0) text += ' ';
      append_float(text, xyz[3 * i + axis]);
    }
    for (std::size_t k = 0; k < fields.size(); ++k) {
      text += ' ';
      if (as_uchar[k]) text += std::to_string(to_uchar((*fields[k])[i]));
      else append_float(text, (*fields[k])[i]);
    }
    text += '\n';
  }
  out.insert(out.end(), text.begin(), text.end());
  return out;
}

void write_ply(const std::string& path, const core::PointCloud& c, PlyFormat f) {
  std::vector<std::uint8_t> bytes;
  try {
    bytes = serialize_ply(c, f);
  } catch (const core::Error& e) {
    throw core::FileError(path, std::string("cannot write: ") + e.what());
  }
  write_file_atomically(path, bytes);
}

}  // namespace sceneflow::io
