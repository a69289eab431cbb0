#include "finite_rows.hpp"

#include <algorithm>
#include <cfloat>
#include <cmath>

#include "sceneflow/core/error.hpp"

namespace sceneflow::io::detail {

namespace {
bool row_finite(const float* row) { return std::isfinite(row[0]) && std::isfinite(row[1]) && std::isfinite(row[2]); }

std::string value_text(float v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  std::string text = std::to_string(v);
  return text;
}
}  // namespace

std::int64_t first_non_finite_row(const core::Points& points) {
  // Branch-free blocks (vectorisable), then a precise search in a bad block.
  constexpr std::size_t kBlock = 3 * 256;
  const float* data = points.data();
  const std::size_t total = static_cast<std::size_t>(points.rows()) * 3;
  for (std::size_t start = 0; start < total; start += kBlock) {
    const std::size_t stop = std::min(total, start + kBlock);
    int bad = 0;
    for (std::size_t i = start; i < stop; ++i) bad |= static_cast<int>(!(std::fabs(data[i]) <= FLT_MAX));
    if (bad == 0) continue;
    for (std::size_t row = start / 3; row < stop / 3; ++row) {
      if (!row_finite(data + 3 * row)) return static_cast<std::int64_t>(row);
    }
  }
  return -1;
}

void clear_non_finite(const core::Points& points, std::vector<std::uint8_t>& keep) {
  const float* data = points.data();
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    if (!row_finite(data + 3 * i)) keep[static_cast<std::size_t>(i)] = 0;
  }
}

std::vector<std::int64_t> kept_indices(const std::vector<std::uint8_t>& keep) {
  std::vector<std::int64_t> indices;
  indices.reserve(keep.size());
  for (std::size_t i = 0; i < keep.size(); ++i) {
    if (keep[i]) indices.push_back(static_cast<std::int64_t>(i));
  }
  return indices;
}

void throw_non_finite(const std::string& path, const std::string& what, const core::Points& points,
                      std::int64_t row) {
  const float* r = points.data() + 3 * row;
  throw core::FileError(path, what + " has a non-finite value at row " + std::to_string(row) + " (" +
                                  value_text(r[0]) + ", " + value_text(r[1]) + ", " + value_text(r[2]) +
                                  "); --drop-non-finite (data.drop_non_finite in a config) drops such points");
}

core::PointCloud finish_cloud(core::PointCloud cloud, const std::string& path, const std::string& what,
                              const ReadOptions& options) {
  const std::int64_t bad = first_non_finite_row(cloud.xyz);
  if (bad >= 0) {
    if (!options.drop_non_finite) throw_non_finite(path, what, cloud.xyz, bad);
    std::vector<std::uint8_t> keep(static_cast<std::size_t>(cloud.xyz.rows()), 1);
    clear_non_finite(cloud.xyz, keep);
    cloud = core::select_points(cloud, kept_indices(keep));
    if (cloud.size() == 0) throw core::FileError(path, what + " has no point with finite coordinates");
  }
  if (cloud.size() == 0) throw core::FileError(path, what + " is empty (0 points)");
  return cloud;
}

}  // namespace sceneflow::io::detail
