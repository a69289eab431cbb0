#include "sceneflow/io/av2_flow_export.hpp"

#include <cmath>

#include "finite_rows.hpp"
#include "sceneflow/core/error.hpp"
#include "sceneflow/io/arrays.hpp"
#include "sceneflow/io/npy.hpp"

namespace sceneflow::io {

namespace {

constexpr double kSweepPeriod = 0.1;  // s: Argoverse 2's LiDAR turns at 10 Hz

std::string quoted(const std::string& name) { return "'" + name + "'"; }

const NpyArray& array(const NpzArchive& archive, const std::string& path, const std::string& name) {
  const auto it = archive.find(name);
  if (it == archive.end()) {
    std::string names;
    for (const auto& entry : archive) names += (names.empty() ? "" : ", ") + entry.first;
    throw core::FileError(path, "Argoverse 2 export without array " + quoted(name) + " (arrays in file: " + names + ")");
  }
  return it->second;
}

core::Points float_rows(const NpzArchive& archive, const std::string& path, const std::string& name) {
  const NpyArray& a = array(archive, path, name);
  if (!is_floating(a.dtype)) {
    throw core::FileError(path, "array " + quoted(name) + " has dtype " + dtype_name(a.dtype) +
                                    ", expected float32 or float64");
  }
  return points_from_array(a, path, name);
}

// The values of a per-row array on the kept rows. The exports store them as integers, bools or floats (NaN on
// the padding rows): a float must be a whole number on every kept row.
std::vector<std::int32_t> per_row(const NpzArchive& archive, const std::string& path, const std::string& name,
                                  Eigen::Index rows, const std::string& of, const std::vector<std::int64_t>& kept) {
  const NpyArray& a = array(archive, path, name);
  if (a.shape.size() != 1 || a.shape[0] != rows) {
    throw core::FileError(path, "array " + quoted(name) + " has shape " + shape_text(a.shape) + " but " + quoted(of) +
                                    " has " + std::to_string(rows) + " rows");
  }
  std::vector<std::int32_t> out;
  out.reserve(kept.size());
  if (!is_floating(a.dtype)) {
    const std::vector<std::int32_t> values = labels_from_array(a, path, name);
    for (std::int64_t r : kept) out.push_back(values[static_cast<std::size_t>(r)]);
    return out;
  }
  const std::vector<float> values = a.to_float32();
  for (std::int64_t r : kept) {
    const float v = values[static_cast<std::size_t>(r)];
    if (!std::isfinite(v) || v != std::round(v) || std::abs(v) > 1e9f) {
      throw core::FileError(path, "array " + quoted(name) + " holds " + std::to_string(v) + " at row " +
                                      std::to_string(r) + ", expected a whole number");
    }
    out.push_back(static_cast<std::int32_t>(v));
  }
  return out;
}

// The finite rows of a NaN-padded sweep; an Inf, or a row only partly NaN, is an error unless the options drop it.
std::vector<std::int64_t> finite_rows(const core::Points& points, const std::string& path, const std::string& name,
                                      const ReadOptions& options) {
  std::vector<std::int64_t> rows;
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    const auto row = points.row(i);
    if (row.allFinite()) {
      rows.push_back(i);
    } else if (!row.array().isNaN().all() && !options.drop_non_finite) {
      detail::throw_non_finite(path, "array " + quoted(name), points, i);
    }
  }
  if (rows.empty()) throw core::FileError(path, "array " + quoted(name) + " has no finite point");
  return rows;
}

std::vector<std::int32_t> non_zero(std::vector<std::int32_t> values) {
  for (auto& v : values) v = v != 0 ? 1 : 0;
  return values;
}

}  // namespace

bool is_av2_flow_export(const NpzArchive& archive) { return archive.count("pc1") > 0 && archive.count("pc2") > 0; }

core::FramePair av2_flow_export_from_npz(const NpzArchive& archive, const std::string& path,
                                         const ReadOptions& options) {
  const core::Points pc1 = float_rows(archive, path, "pc1");
  const core::Points pc2 = float_rows(archive, path, "pc2");
  const Eigen::Index m1 = pc1.rows(), m2 = pc2.rows();
  const std::vector<std::int64_t> rows1 = finite_rows(pc1, path, "pc1", options);
  const std::vector<std::int64_t> rows2 = finite_rows(pc2, path, "pc2", options);

  // Position of each pc1 row among the kept ones (-1: padding).
  std::vector<std::int64_t> kept_at(static_cast<std::size_t>(m1), -1);
  for (std::size_t k = 0; k < rows1.size(); ++k) kept_at[static_cast<std::size_t>(rows1[k])] = static_cast<std::int64_t>(k);

  const std::vector<std::int32_t> valid_rows = labels_from_array(array(archive, path, "pc1_flows_valid_idx"), path,
                                                                 "pc1_flows_valid_idx");
  const core::Points truth = float_rows(archive, path, "gt_flow_0_1");
  if (truth.rows() != m1) {
    throw core::FileError(path, "array 'gt_flow_0_1' has " + std::to_string(truth.rows()) + " rows but 'pc1' has " +
                                    std::to_string(m1));
  }

  core::FramePair pair;
  pair.pos1 = core::select_rows(pc1, rows1);
  pair.pos2 = core::select_rows(pc2, rows2);
  const auto n1 = static_cast<std::size_t>(rows1.size());
  core::Points flow = core::Points::Zero(static_cast<Eigen::Index>(n1), 3);
  std::vector<std::int32_t> valid(n1, 0);
  std::vector<std::int64_t> valid_positions;  // in pos1, in the order of pc1_flows_valid_idx (est_flow's rows)
  valid_positions.reserve(valid_rows.size());
  for (std::size_t v = 0; v < valid_rows.size(); ++v) {
    const std::int64_t r = valid_rows[v];
    if (r < 0 || r >= m1) {
      throw core::FileError(path, "array 'pc1_flows_valid_idx' entry " + std::to_string(v) + " is " +
                                      std::to_string(r) + ", outside pc1's " + std::to_string(m1) + " rows");
    }
    const std::int64_t k = kept_at[static_cast<std::size_t>(r)];
    if (k < 0) {
      throw core::FileError(path, "array 'pc1_flows_valid_idx' entry " + std::to_string(v) + " names row " +
                                      std::to_string(r) + " of pc1, which is not a finite point");
    }
    if (!truth.row(r).allFinite()) {
      throw core::FileError(path, "array 'gt_flow_0_1' has no finite flow at row " + std::to_string(r) +
                                      ", which 'pc1_flows_valid_idx' lists as valid");
    }
    flow.row(k) = truth.row(r);
    valid[static_cast<std::size_t>(k)] = 1;
    valid_positions.push_back(k);
  }
  pair.flow = std::move(flow);
  pair.labels["valid"] = std::move(valid);

  const std::vector<std::int32_t> classes1 = per_row(archive, path, "pc1_classes", m1, "pc1", rows1);
  std::vector<std::int32_t> foreground(n1);
  for (std::size_t i = 0; i < n1; ++i) foreground[i] = classes1[i] >= 0 ? 1 : 0;
  pair.labels["av2_category"] = classes1;
  pair.labels["foreground"] = std::move(foreground);
  pair.labels["ground"] = non_zero(per_row(archive, path, "ground1", m1, "pc1", rows1));
  pair.labels2["ground"] = non_zero(per_row(archive, path, "ground2", m2, "pc2", rows2));
  if (archive.count("pc2_classes") > 0) {
    pair.labels2["av2_category"] = per_row(archive, path, "pc2_classes", m2, "pc2", rows2);
  }

  if (archive.count("est_flow") > 0) {
    const core::Points estimate = float_rows(archive, path, "est_flow");
    if (estimate.rows() != static_cast<Eigen::Index>(valid_rows.size())) {
      throw core::FileError(path, "array 'est_flow' has " + std::to_string(estimate.rows()) +
                                      " rows but 'pc1_flows_valid_idx' has " + std::to_string(valid_rows.size()));
    }
    core::Points expanded = core::Points::Constant(static_cast<Eigen::Index>(n1), 3, std::nanf(""));
    for (std::size_t v = 0; v < valid_positions.size(); ++v) {
      expanded.row(valid_positions[v]) = estimate.row(static_cast<Eigen::Index>(v));
    }
    pair.estimates["est_flow"] = std::move(expanded);
  }
  pair.ego_motion = Eigen::Matrix4d::Identity();
  pair.dt = kSweepPeriod;
  return pair;
}

}  // namespace sceneflow::io
