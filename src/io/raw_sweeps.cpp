#include "sceneflow/io/raw_sweeps.hpp"

#include <cstring>

#include "finite_rows.hpp"
#include "file_buffer.hpp"
#include "sceneflow/core/error.hpp"
#include "sceneflow/io/atomic_file.hpp"

namespace sceneflow::io {

namespace {

/// Splits `size` bytes of interleaved float32 records (x y z f0 f1 ...) into
/// xyz and one field per extra column.
core::PointCloud parse_records(const std::uint8_t* data, std::size_t size, const std::string& name,
                               const ReadOptions& o, const std::vector<std::string>& extra, const char* layout) {
  const std::size_t columns = 3 + extra.size();
  const std::size_t record = columns * sizeof(float);
  if (size % record != 0) {
    throw core::FileError(name, "size " + std::to_string(size) + " bytes is not a multiple of " +
                                    std::to_string(record) + " (" + layout + ", float32 each): truncated or not a " +
                                    "sweep of this format");
  }
  const std::size_t n = size / record;
  core::PointCloud cloud;
  cloud.xyz.resize(static_cast<Eigen::Index>(n), 3);
  std::vector<std::vector<float>*> outputs;
  for (const std::string& field : extra) {
    std::vector<float>& values = cloud.fields[field];
    values.resize(n);
    outputs.push_back(&values);
  }
  float* xyz = cloud.xyz.data();
  float row[8];
  for (std::size_t i = 0; i < n; ++i) {
    std::memcpy(row, data + i * record, record);  // the byte buffer need not be float-aligned
    xyz[3 * i] = row[0];
    xyz[3 * i + 1] = row[1];
    xyz[3 * i + 2] = row[2];
    for (std::size_t k = 0; k < outputs.size(); ++k) (*outputs[k])[i] = row[3 + k];
  }
  return detail::finish_cloud(std::move(cloud), name, "the sweep", o);
}

std::vector<std::uint8_t> serialize_records(const core::PointCloud& c, const std::string& path,
                                            const std::vector<std::string>& extra) {
  const std::size_t n = static_cast<std::size_t>(c.size());
  std::vector<const float*> inputs;
  for (const std::string& field : extra) {
    const auto it = c.fields.find(field);
    if (it == c.fields.end()) {
      inputs.push_back(nullptr);
      continue;
    }
    if (it->second.size() != n) {
      throw core::FileError(path, "cannot write: field '" + field + "' has " + std::to_string(it->second.size()) +
                                      " values but the cloud has " + std::to_string(n) + " points");
    }
    inputs.push_back(it->second.data());
  }
  const std::size_t columns = 3 + extra.size();
  std::vector<std::uint8_t> bytes(n * columns * sizeof(float));
  const float* xyz = c.xyz.data();
  float row[8];
  for (std::size_t i = 0; i < n; ++i) {
    row[0] = xyz[3 * i];
    row[1] = xyz[3 * i + 1];
    row[2] = xyz[3 * i + 2];
    for (std::size_t k = 0; k < inputs.size(); ++k) row[3 + k] = inputs[k] != nullptr ? inputs[k][i] : 0.0f;
    std::memcpy(bytes.data() + i * columns * sizeof(float), row, columns * sizeof(float));
  }
  return bytes;
}

const std::vector<std::string> kKittiFields{"intensity"};
const std::vector<std::string> kNuscenesFields{"intensity", "ring"};

}  // namespace

core::PointCloud parse_kitti_bin(const std::uint8_t* data, std::size_t size, const std::string& name,
                                 const ReadOptions& o) {
  return parse_records(data, size, name, o, kKittiFields, "x y z intensity");
}

core::PointCloud parse_nuscenes_bin(const std::uint8_t* data, std::size_t size, const std::string& name,
                                    const ReadOptions& o) {
  return parse_records(data, size, name, o, kNuscenesFields, "x y z intensity ring");
}

core::PointCloud read_kitti_bin(const std::string& path, const ReadOptions& o) {
  const detail::FileBuffer bytes = detail::read_file_buffer(path);
  return parse_kitti_bin(bytes.data.get(), bytes.size, path, o);
}

core::PointCloud read_nuscenes_bin(const std::string& path, const ReadOptions& o) {
  const detail::FileBuffer bytes = detail::read_file_buffer(path);
  return parse_nuscenes_bin(bytes.data.get(), bytes.size, path, o);
}

void write_kitti_bin(const std::string& path, const core::PointCloud& c) {
  write_file_atomically(path, serialize_records(c, path, kKittiFields));
}

void write_nuscenes_bin(const std::string& path, const core::PointCloud& c) {
  write_file_atomically(path, serialize_records(c, path, kNuscenesFields));
}

}  // namespace sceneflow::io
