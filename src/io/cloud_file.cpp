#include "sceneflow/io/cloud_file.hpp"

#include <algorithm>
#include <cctype>

#include "finite_rows.hpp"
#include "sceneflow/core/error.hpp"
#include "sceneflow/io/arrays.hpp"
#include "sceneflow/io/npz.hpp"
#include "sceneflow/io/pcd.hpp"
#include "sceneflow/io/ply.hpp"
#include "sceneflow/io/raw_sweeps.hpp"
#include "zstd_buffer.hpp"

namespace sceneflow::io {

namespace {

enum class CloudFormat { kKittiBin, kNuscenesBin, kPly, kPcd, kNpy, kNpz, kUnknown };

bool ends_with(const std::string& text, const std::string& suffix) {
  return text.size() >= suffix.size() && text.compare(text.size() - suffix.size(), suffix.size(), suffix) == 0;
}

std::string supported_list() {
  std::string text;
  for (const std::string& ext : supported_cloud_extensions()) text += (text.empty() ? "" : ", ") + ext;
  return text;
}

// The format of the name without a trailing ".zst": the readers inflate such files as they read them.
CloudFormat format_of(const std::string& path) {
  std::string lower = detail::without_zstd_suffix(path);
  std::transform(lower.begin(), lower.end(), lower.begin(), [](unsigned char c) { return std::tolower(c); });
  // ".pcd.bin" before ".bin": nuScenes sweeps end in both.
  if (ends_with(lower, ".pcd.bin")) return CloudFormat::kNuscenesBin;
  if (ends_with(lower, ".bin")) return CloudFormat::kKittiBin;
  if (ends_with(lower, ".ply")) return CloudFormat::kPly;
  if (ends_with(lower, ".pcd")) return CloudFormat::kPcd;
  if (ends_with(lower, ".npy")) return CloudFormat::kNpy;
  if (ends_with(lower, ".npz")) return CloudFormat::kNpz;
  return CloudFormat::kUnknown;
}

[[noreturn]] void throw_unknown(const std::string& path) {
  throw core::FileError(path, "unknown point-cloud file extension (supported: " + supported_list() +
                                  ", each also zstd-compressed with .zst appended)");
}

void require_float(const NpyArray& a, const std::string& path, const std::string& name) {
  if (!is_floating(a.dtype)) {
    throw core::FileError(path, "array '" + name + "' has dtype " + dtype_name(a.dtype) +
                                    ", expected float32 or float64");
  }
}

core::PointCloud cloud_from_npy(const NpyArray& a, const std::string& path) {
  if (a.shape.size() != 2 || a.shape[1] < 3) {
    throw core::FileError(path, "array has shape " + shape_text(a.shape) + ", expected [N,3] or more columns");
  }
  require_float(a, path, "array");
  const std::vector<float> values = a.to_float32();
  const auto n = static_cast<std::size_t>(a.shape[0]);
  const auto columns = static_cast<std::size_t>(a.shape[1]);
  core::PointCloud cloud;
  cloud.xyz.resize(static_cast<Eigen::Index>(n), 3);
  std::vector<std::vector<float>*> extra;
  for (std::size_t c = 3; c < columns; ++c) {
    std::vector<float>& field = cloud.fields["column_" + std::to_string(c)];
    field.resize(n);
    extra.push_back(&field);
  }
  float* xyz = cloud.xyz.data();
  for (std::size_t i = 0; i < n; ++i) {
    const float* row = values.data() + i * columns;
    xyz[3 * i] = row[0];
    xyz[3 * i + 1] = row[1];
    xyz[3 * i + 2] = row[2];
    for (std::size_t c = 3; c < columns; ++c) (*extra[c - 3])[i] = row[c];
  }
  return cloud;
}

core::PointCloud cloud_from_npz(const NpzArchive& archive, const std::string& path) {
  for (const char* name : {"points", "pos1", "points1"}) {
    const auto it = archive.find(name);
    if (it == archive.end()) continue;
    require_float(it->second, path, name);
    core::PointCloud cloud;
    cloud.xyz = points_from_array(it->second, path, name);
    if (std::string(name) == "points") {
      for (const auto& [key, array] : archive) {
        if (key == "points" || array.shape.size() != 1 || array.shape[0] != cloud.size() ||
            array.dtype == DType::kBool) {
          continue;
        }
        cloud.fields[key] = array.to_float32();
      }
    }
    return cloud;
  }
  std::string names;
  for (const auto& entry : archive) names += (names.empty() ? "" : ", ") + entry.first;
  throw core::FileError(path, "no 'points', 'pos1' or 'points1' array (arrays in file: " +
                                  (names.empty() ? std::string("none") : names) + ")");
}

}  // namespace

const std::vector<std::string>& supported_cloud_extensions() {
  static const std::vector<std::string> kExtensions{".bin", ".pcd.bin", ".ply", ".pcd", ".npy", ".npz"};
  return kExtensions;
}

bool has_cloud_extension(const std::string& path) { return format_of(path) != CloudFormat::kUnknown; }

core::PointCloud read_cloud(const std::string& path, const ReadOptions& o) {
  switch (format_of(path)) {
    case CloudFormat::kKittiBin: return read_kitti_bin(path, o);
    case CloudFormat::kNuscenesBin: return read_nuscenes_bin(path, o);
    case CloudFormat::kPly: return read_ply(path, o);
    case CloudFormat::kPcd: return read_pcd(path, o);
    case CloudFormat::kNpy: return detail::finish_cloud(cloud_from_npy(read_npy(path), path), path, "the array", o);
    case CloudFormat::kNpz: {
      core::PointCloud cloud = cloud_from_npz(read_npz(path), path);
      return detail::finish_cloud(std::move(cloud), path, "the points array", o);
    }
    case CloudFormat::kUnknown: break;
  }
  throw_unknown(path);
}

void write_cloud(const std::string& path, const core::PointCloud& c) {
  const CloudFormat format = format_of(path);
  if (format == CloudFormat::kUnknown) throw_unknown(path);
  if (detail::is_zstd_path(path)) throw core::FileError(path, "cannot write zstd-compressed clouds: drop the .zst");
  const auto n = static_cast<std::size_t>(c.size());
  for (const auto& [name, values] : c.fields) {
    if (values.size() != n) {
      throw core::FileError(path, "cannot write: field '" + name + "' has " + std::to_string(values.size()) +
                                      " values but the cloud has " + std::to_string(n) + " points");
    }
  }
  switch (format) {
    case CloudFormat::kKittiBin: return write_kitti_bin(path, c);
    case CloudFormat::kNuscenesBin: return write_nuscenes_bin(path, c);
    case CloudFormat::kPly: return write_ply(path, c);
    case CloudFormat::kPcd: return write_pcd(path, c);
    case CloudFormat::kNpy: {
      const std::size_t columns = 3 + c.fields.size();
      std::vector<float> values(n * columns);
      const float* xyz = c.xyz.data();
      for (std::size_t i = 0; i < n; ++i) {
        float* row = values.data() + i * columns;
        row[0] = xyz[3 * i], row[1] = xyz[3 * i + 1], row[2] = xyz[3 * i + 2];
        std::size_t k = 3;
        for (const auto& entry : c.fields) row[k++] = entry.second[i];
      }
      return write_npy(path, NpyArray::from_vector(std::move(values), {static_cast<std::int64_t>(n),
                                                                       static_cast<std::int64_t>(columns)}));
    }
    case CloudFormat::kNpz: {
      NpzArchive archive;
      archive["points"] = array_from_points(c.xyz);
      for (const auto& [name, values] : c.fields) {
        if (name.empty() || name == "points" || name.find('/') != std::string::npos) {
          throw core::FileError(path, "cannot write: field name '" + name + "' cannot be an array name here");
        }
        archive[name] = NpyArray::from_vector(values, {static_cast<std::int64_t>(n)});
      }
      return write_npz(path, archive, true);
    }
    case CloudFormat::kUnknown: break;
  }
}

}  // namespace sceneflow::io
