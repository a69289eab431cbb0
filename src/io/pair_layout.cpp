#include "pair_layout.hpp"

#include <Eigen/LU>
#include <cmath>
#include <cstring>
#include <set>

#include "finite_rows.hpp"
#include "sceneflow/core/error.hpp"
#include "sceneflow/io/arrays.hpp"

namespace sceneflow::io::detail {

namespace {

std::string array_list(const NpzArchive& archive) {
  if (archive.empty()) return "none";
  std::string text;
  for (const auto& entry : archive) text += (text.empty() ? "" : ", ") + entry.first;
  return text;
}

std::string quoted(const std::string& name) { return "'" + name + "'"; }

core::Points float_points(const NpzArchive& archive, const std::string& path, const std::string& name) {
  const auto it = archive.find(name);
  if (it == archive.end()) {
    throw core::FileError(path, "missing array " + quoted(name) + " (arrays in file: " + array_list(archive) + ")");
  }
  const NpyArray& array = it->second;
  if (!is_floating(array.dtype)) {
    throw core::FileError(path, "array " + quoted(name) + " has dtype " + dtype_name(array.dtype) +
                                    ", expected float32 or float64");
  }
  return points_from_array(array, path, name);
}

std::optional<core::Points> optional_points(const NpzArchive& archive, const std::string& path,
                                            const char* name, const std::string& length_name,
                                            Eigen::Index expected_rows) {
  if (name == nullptr || archive.count(name) == 0) return std::nullopt;
  core::Points points = float_points(archive, path, name);
  if (points.rows() != expected_rows) {
    throw core::FileError(path, "array " + quoted(name) + " has " + std::to_string(points.rows()) + " rows but " +
                                    quoted(length_name) + " has " + std::to_string(expected_rows));
  }
  return points;
}

/// Returns true when some row of `points` is non-finite (and clears it in `keep`).
bool check_finite(const core::Points& points, const std::string& path, const std::string& name,
                  const ReadOptions& options, std::vector<std::uint8_t>& keep) {
  const std::int64_t bad = first_non_finite_row(points);
  if (bad < 0) return false;
  if (!options.drop_non_finite) throw_non_finite(path, "array " + quoted(name), points, bad);
  if (keep.empty()) keep.assign(static_cast<std::size_t>(points.rows()), 1);
  clear_non_finite(points, keep);
  return true;
}

bool ends_with_2(const std::string& name) { return name.size() > 1 && name.back() == '2'; }

std::vector<double> to_float64(const NpyArray& a) {
  if (a.dtype == DType::kFloat64) {
    std::vector<double> out(static_cast<std::size_t>(a.numel()));
    std::memcpy(out.data(), a.bytes.data(), out.size() * sizeof(double));
    return out;
  }
  const std::vector<float> f = a.to_float32();
  return {f.begin(), f.end()};
}

constexpr const char* kEgoMotion = "ego_motion";
constexpr const char* kDt = "dt";

// The optional 4x4 ego motion: finite, last row (0 0 0 1), a rotation block within 1e-3 of orthonormal with
// determinant +1.
std::optional<Eigen::Matrix4d> optional_ego_motion(const NpzArchive& archive, const std::string& path) {
  const auto it = archive.find(kEgoMotion);
  if (it == archive.end()) return std::nullopt;
  const NpyArray& a = it->second;
  if (!is_floating(a.dtype) || a.shape != std::vector<std::int64_t>{4, 4}) {
    throw core::FileError(path, "array 'ego_motion' must be a float [4,4] matrix, got " + dtype_name(a.dtype) + " " +
                                    shape_text(a.shape));
  }
  const std::vector<double> v = to_float64(a);
  Eigen::Matrix4d m;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m(r, c) = v[static_cast<std::size_t>(r * 4 + c)];
  if (!m.allFinite()) throw core::FileError(path, "array 'ego_motion' has non-finite values");
  const Eigen::Matrix3d r = m.topLeftCorner<3, 3>();
  const bool rigid = (m.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() < 1e-6 &&
                     (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() < 1e-3 &&
                     r.determinant() > 0;
  if (!rigid) throw core::FileError(path, "array 'ego_motion' is not a rigid motion [R t; 0 0 0 1]");
  return m;
}

std::optional<double> optional_dt(const NpzArchive& archive, const std::string& path) {
  const auto it = archive.find(kDt);
  if (it == archive.end()) return std::nullopt;
  const NpyArray& a = it->second;
  if (!is_floating(a.dtype) || a.numel() != 1 || a.shape.size() > 1) {
    throw core::FileError(path, "array 'dt' must be one float (seconds), got " + dtype_name(a.dtype) + " " +
                                    shape_text(a.shape));
  }
  const double dt = to_float64(a).front();
  if (!(dt > 0) || !std::isfinite(dt)) throw core::FileError(path, "array 'dt' must be > 0 seconds");
  return dt;
}

}  // namespace

core::FramePair pair_from_archive(const NpzArchive& archive, const std::string& path, const ReadOptions& options,
                                  const PairArrayNames& names) {
  core::FramePair pair;
  pair.pos1 = float_points(archive, path, names.pos1);
  pair.pos2 = float_points(archive, path, names.pos2);
  const Eigen::Index n1 = pair.pos1.rows();
  const Eigen::Index n2 = pair.pos2.rows();
  if (n1 == 0) throw core::FileError(path, "array " + quoted(names.pos1) + " is empty (0 points)");
  if (n2 == 0) throw core::FileError(path, "array " + quoted(names.pos2) + " is empty (0 points)");
  pair.flow = optional_points(archive, path, names.flow, names.pos1, n1);
  pair.color1 = optional_points(archive, path, names.color1, names.pos1, n1);
  pair.color2 = optional_points(archive, path, names.color2, names.pos2, n2);

  pair.ego_motion = optional_ego_motion(archive, path);
  pair.dt = optional_dt(archive, path);

  std::set<std::string> known{names.pos1, names.pos2, names.flow, names.color1, names.color2, kEgoMotion, kDt};
  if (names.valid != nullptr) {
    known.insert(names.valid);
    const auto it = archive.find(names.valid);
    if (it != archive.end()) {
      std::vector<std::int32_t> valid = labels_from_array(it->second, path, names.valid);
      if (static_cast<Eigen::Index>(valid.size()) != n1) {
        throw core::FileError(path, "array " + quoted(names.valid) + " has " + std::to_string(valid.size()) +
                                        " entries but " + quoted(names.pos1) + " has " + std::to_string(n1));
      }
      pair.labels["valid"] = std::move(valid);
    }
  }
  for (const auto& [name, array] : archive) {
    if (known.count(name) > 0 || !is_label_array(array)) continue;
    const Eigen::Index length = array.shape[0];
    if (ends_with_2(name) && length == n2) {
      pair.labels2[name.substr(0, name.size() - 1)] = labels_from_array(array, path, name);
    } else if (length == n1) {
      if (pair.labels.count(name) > 0) {  // only "valid", taken by the layout's mask array
        throw core::FileError(path, "array " + quoted(name) + " collides with the label read from " +
                                        quoted(names.valid != nullptr ? names.valid : "?"));
      }
      pair.labels[name] = labels_from_array(array, path, name);
    } else {
      throw core::FileError(path, "label array " + quoted(name) + " has " + std::to_string(length) +
                                      " entries but " + quoted(names.pos1) + " has " + std::to_string(n1) +
                                      " and " + quoted(names.pos2) + " has " + std::to_string(n2));
    }
  }

  // keep1/keep2 stay empty (nothing dropped) unless a non-finite row turns up.
  std::vector<std::uint8_t> keep1, keep2;
  bool drop1 = check_finite(pair.pos1, path, names.pos1, options, keep1);
  if (pair.flow) drop1 |= check_finite(*pair.flow, path, names.flow, options, keep1);
  if (pair.color1) drop1 |= check_finite(*pair.color1, path, names.color1, options, keep1);
  bool drop2 = check_finite(pair.pos2, path, names.pos2, options, keep2);
  if (pair.color2) drop2 |= check_finite(*pair.color2, path, names.color2, options, keep2);
  if (drop1 || drop2) {
    if (!drop1) keep1.assign(static_cast<std::size_t>(n1), 1);
    if (!drop2) keep2.assign(static_cast<std::size_t>(n2), 1);
    const std::vector<std::int64_t> kept1 = kept_indices(keep1);
    const std::vector<std::int64_t> kept2 = kept_indices(keep2);
    if (kept1.empty()) throw core::FileError(path, "array " + quoted(names.pos1) + " has no finite point");
    if (kept2.empty()) throw core::FileError(path, "array " + quoted(names.pos2) + " has no finite point");
    pair = core::select_points(pair, kept1, kept2);
  }
  return pair;
}

namespace {

void check_rows(const std::optional<core::Points>& points, const std::string& path, const char* name,
                const std::string& length_name, Eigen::Index expected) {
  if (points && points->rows() != expected) {
    throw core::FileError(path, "cannot write: " + quoted(name) + " has " + std::to_string(points->rows()) +
                                    " rows but " + quoted(length_name) + " has " + std::to_string(expected));
  }
}

void check_label_name(const std::string& name, const std::string& path) {
  if (name.empty()) throw core::FileError(path, "cannot write: a label has an empty name");
  if (name.find('/') != std::string::npos || name.find('\0') != std::string::npos) {
    throw core::FileError(path, "cannot write: label name " + quoted(name) + " contains '/' or NUL");
  }
}

}  // namespace

NpzArchive pair_to_archive(const core::FramePair& pair, const std::string& path, const PairArrayNames& names) {
  const Eigen::Index n1 = pair.pos1.rows();
  const Eigen::Index n2 = pair.pos2.rows();
  if (n1 == 0) throw core::FileError(path, "cannot write: " + quoted(names.pos1) + " is empty (0 points)");
  if (n2 == 0) throw core::FileError(path, "cannot write: " + quoted(names.pos2) + " is empty (0 points)");
  check_rows(pair.flow, path, names.flow, names.pos1, n1);
  check_rows(pair.color1, path, names.color1, names.pos1, n1);
  check_rows(pair.color2, path, names.color2, names.pos2, n2);

  NpzArchive archive;
  archive[names.pos1] = array_from_points(pair.pos1);
  archive[names.pos2] = array_from_points(pair.pos2);
  if (pair.flow) archive[names.flow] = array_from_points(*pair.flow);
  if (pair.color1) archive[names.color1] = array_from_points(*pair.color1);
  if (pair.color2) archive[names.color2] = array_from_points(*pair.color2);
  if (pair.ego_motion) {
    const Eigen::Matrix<double, 4, 4, Eigen::RowMajor> m = *pair.ego_motion;
    archive[kEgoMotion] = NpyArray::from_vector(std::vector<double>(m.data(), m.data() + 16), {4, 4});
  }
  if (pair.dt) archive[kDt] = NpyArray::from_vector(std::vector<double>{*pair.dt}, {});

  auto add_label = [&](const std::string& array_name, const std::string& what,
                       const std::vector<std::int32_t>& values, Eigen::Index expected, const std::string& length_name) {
    check_label_name(array_name, path);
    if (static_cast<Eigen::Index>(values.size()) != expected) {
      throw core::FileError(path, "cannot write: " + what + " has " + std::to_string(values.size()) +
                                      " entries but " + quoted(length_name) + " has " + std::to_string(expected));
    }
    if (!archive.emplace(array_name, array_from_labels(values)).second) {
      throw core::FileError(path, "cannot write: " + what + " would be stored as array " + quoted(array_name) +
                                      ", which is already taken");
    }
  };
  for (const auto& [name, values] : pair.labels) {
    if (names.valid != nullptr && name == "valid") {
      if (static_cast<Eigen::Index>(values.size()) != n1) {
        throw core::FileError(path, "cannot write: label 'valid' has " + std::to_string(values.size()) +
                                        " entries but " + quoted(names.pos1) + " has " + std::to_string(n1));
      }
      std::vector<bool> mask(values.size());
      for (std::size_t i = 0; i < values.size(); ++i) mask[i] = values[i] != 0;
      archive[names.valid] = NpyArray::from_vector(std::move(mask), {n1});
      continue;
    }
    add_label(name, "label " + quoted(name), values, n1, names.pos1);
  }
  for (const auto& [name, values] : pair.labels2) {
    check_label_name(name, path);
    add_label(name + "2", "frame-2 label " + quoted(name), values, n2, names.pos2);
  }
  return archive;
}

}  // namespace sceneflow::io::detail
