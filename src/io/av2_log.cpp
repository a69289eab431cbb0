// Argoverse 2 sensor logs: sweeps, city-from-ego poses and the annotated cuboids that give scene-flow labels.

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <system_error>
#include <unordered_map>

#include "finite_rows.hpp"
#include "sceneflow/core/error.hpp"
#include "sceneflow/io/av2_categories.hpp"
#include "sceneflow/io/atomic_file.hpp"
#include "sceneflow/io/feather.hpp"
#include "sceneflow/io/npy.hpp"
#include "sweep_log_detail.hpp"
#include "text_scanner.hpp"

namespace sceneflow::io::detail {

namespace fs = std::filesystem;

Eigen::Matrix4d rigid_from_quaternion(double qw, double qx, double qy, double qz, double tx, double ty, double tz) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  // Scaled by the largest component first: the norm of a quaternion with components near 1e154 overflows.
  const double scale = std::max({std::abs(qw), std::abs(qx), std::abs(qy), std::abs(qz)});
  if (scale > 0) {
    m.topLeftCorner<3, 3>() =
        Eigen::Quaterniond(qw / scale, qx / scale, qy / scale, qz / scale).normalized().toRotationMatrix();
  }
  m(0, 3) = tx;
  m(1, 3) = ty;
  m(2, 3) = tz;
  return m;
}

Eigen::Matrix4d inverse_rigid(const Eigen::Matrix4d& m) {
  Eigen::Matrix4d inv = Eigen::Matrix4d::Identity();
  inv.topLeftCorner<3, 3>() = m.topLeftCorner<3, 3>().transpose();
  inv.topRightCorner<3, 1>() = -inv.topLeftCorner<3, 3>() * m.topRightCorner<3, 1>();
  return inv;
}

namespace {

// The seven pose columns (qw qx qy qz tx_m ty_m tz_m) of row i as a rigid transform; FileError on a non-finite
// value or a zero quaternion.
struct PoseColumns {
  std::vector<double> qw, qx, qy, qz, tx, ty, tz;

  PoseColumns(const FeatherTable& t) {
    qw = t.numbers("qw");
    qx = t.numbers("qx");
    qy = t.numbers("qy");
    qz = t.numbers("qz");
    tx = t.numbers("tx_m");
    ty = t.numbers("ty_m");
    tz = t.numbers("tz_m");
  }

  Eigen::Matrix4d pose(std::size_t i, const std::string& path) const {
    const double v[] = {qw[i], qx[i], qy[i], qz[i], tx[i], ty[i], tz[i]};
    for (double x : v) {
      if (!std::isfinite(x)) throw core::FileError(path, "row " + std::to_string(i) + " has a non-finite pose value");
    }
    if (std::sqrt(qw[i] * qw[i] + qx[i] * qx[i] + qy[i] * qy[i] + qz[i] * qz[i]) < 1e-6) {
      throw core::FileError(path, "row " + std::to_string(i) + " has a zero rotation quaternion");
    }
    return rigid_from_quaternion(qw[i], qx[i], qy[i], qz[i], tx[i], ty[i], tz[i]);
  }
};

std::unique_ptr<LogAnnotations> read_annotations(const fs::path& path) {
  const std::string name = path.string();
  const FeatherTable table = read_feather(name);
  const std::vector<std::int64_t> times = table.integers("timestamp_ns");
  const std::vector<std::string> tracks = table.strings("track_uuid");
  const std::vector<double> length = table.numbers("length_m"), width = table.numbers("width_m"),
                            height = table.numbers("height_m");
  const PoseColumns poses(table);
  const std::vector<std::string> categories =
      table.has_column("category") ? table.strings("category") : std::vector<std::string>(times.size());
  auto annotations = std::make_unique<LogAnnotations>();
  annotations->has_categories = table.has_column("category");
  std::unordered_map<std::string, std::int32_t> track_index;
  for (std::size_t i = 0; i < times.size(); ++i) {
    const double dims[] = {length[i], width[i], height[i]};
    for (double d : dims) {
      if (!(d >= 0) || !std::isfinite(d)) {
        throw core::FileError(name, "row " + std::to_string(i) + " has a cuboid size that is not a finite length");
      }
    }
    const auto [it, added] = track_index.emplace(tracks[i], static_cast<std::int32_t>(track_index.size() + 1));
    Cuboid cuboid;
    cuboid.track = it->second;
    const std::int32_t category = av2_category_index(categories[i]);
    cuboid.category = category >= 0 ? category : -2;
    cuboid.size = Eigen::Vector3d(length[i], width[i], height[i]);
    cuboid.ego_from_box = poses.pose(i, name);
    annotations->by_time[times[i]].push_back(cuboid);
  }
  return annotations;
}

}  // namespace

Av2Index read_av2_index(const std::string& directory) {
  const fs::path dir(directory);
  const fs::path lidar = dir / "sensors" / "lidar";
  Av2Index index;
  std::error_code ec;
  fs::directory_iterator it(lidar, ec);
  if (ec) throw core::FileError(lidar.string(), "cannot list the folder: " + ec.message());
  std::vector<std::pair<std::int64_t, fs::path>> found;
  for (fs::directory_iterator end; it != end; it.increment(ec)) {
    if (ec) throw core::FileError(lidar.string(), "cannot list the folder: " + ec.message());
    const fs::path& p = it->path();
    if (p.extension() != ".feather" || !is_file(p)) continue;
    std::int64_t stamp = 0;
    if (!parse_int64(p.stem().string(), stamp)) {
      throw core::FileError(p.string(), "is not named by its timestamp in nanoseconds (<timestamp_ns>.feather)");
    }
    found.emplace_back(stamp, p);
  }
  std::sort(found.begin(), found.end());
  for (const auto& [stamp, p] : found) index.sweeps.push_back({p.string(), p.stem().string(), stamp, {}});

  const fs::path pose_path = dir / "city_SE3_egovehicle.feather";
  if (is_file(pose_path)) {
    const FeatherTable table = read_feather(pose_path.string());
    const std::vector<std::int64_t> times = table.integers("timestamp_ns");
    const PoseColumns columns(table);
    std::unordered_map<std::int64_t, std::size_t> row_of;
    for (std::size_t i = 0; i < times.size(); ++i) row_of.emplace(times[i], i);
    std::int64_t without = 0;
    for (LogSweep& sweep : index.sweeps) {
      const auto row = row_of.find(*sweep.timestamp_ns);
      if (row == row_of.end()) {
        ++without;
        continue;
      }
      sweep.pose = columns.pose(row->second, pose_path.string());
    }
    if (without > 0) {
      index.notes.push_back(std::to_string(without) + " sweeps have no pose in " + pose_path.string() +
                            " at their timestamp: their pairs have no ego motion");
    }
  } else {
    index.notes.push_back("no city_SE3_egovehicle.feather: the log has no poses");
  }
  const fs::path annotation_path = dir / "annotations.feather";
  if (is_file(annotation_path)) {
    index.annotations = read_annotations(annotation_path);
    index.annotations->has_cuboids = true;
  } else {
    index.notes.push_back("no annotations.feather: the pairs have no ground truth");
  }
  std::optional<GroundRaster> raster = read_ground_raster((dir / "map").string());
  if (raster) {
    if (!index.annotations) index.annotations = std::make_unique<LogAnnotations>();
    index.annotations->ground = std::move(raster);
  } else {
    index.notes.push_back("no map/*_ground_height_surface____*.npy: ground is not labeled, use --ground ransac");
  }
  return index;
}

std::vector<std::int32_t> GroundRaster::ground(const core::Points& points, const Eigen::Matrix4d& city_from_ego,
                                               double threshold) const {
  std::vector<std::int32_t> out(static_cast<std::size_t>(points.rows()), 0);
  const Eigen::Matrix3d r = city_from_ego.topLeftCorner<3, 3>();
  const Eigen::Vector3d t = city_from_ego.topRightCorner<3, 1>();
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    const Eigen::Vector3d city = r * points.row(i).transpose().cast<double>() + t;
    const Eigen::Vector2d pixel = scale * (rotation * city.head<2>() + translation);
    // Truncated to the pixel, as the Argoverse 2 map API indexes its raster.
    if (!(pixel.x() >= 0 && pixel.y() >= 0 && pixel.x() < static_cast<double>(cols) &&
          pixel.y() < static_cast<double>(rows))) {
      continue;
    }
    const auto row = static_cast<std::int64_t>(pixel.y()), col = static_cast<std::int64_t>(pixel.x());
    const float height = heights[static_cast<std::size_t>(row * cols + col)];
    if (std::isfinite(height) && std::abs(city.z() - height) <= threshold) out[static_cast<std::size_t>(i)] = 1;
  }
  return out;
}

std::optional<GroundRaster> read_ground_raster(const std::string& map_dir) {
  std::error_code ec;
  if (!fs::is_directory(map_dir, ec)) return std::nullopt;
  fs::path raster_path, sim2_path;
  for (const auto& entry : fs::directory_iterator(map_dir, ec)) {
    const std::string name = entry.path().filename().string();
    if (name.find("_ground_height_surface____") != std::string::npos && entry.path().extension() == ".npy") {
      raster_path = entry.path();
    }
    const std::string suffix = "___img_Sim2_city.json";
    if (name.size() > suffix.size() && name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0) {
      sim2_path = entry.path();
    }
  }
  if (raster_path.empty()) return std::nullopt;
  if (sim2_path.empty()) {
    throw core::FileError(raster_path.string(), "has no *___img_Sim2_city.json beside it to place it in the city");
  }
  GroundRaster g;
  const NpyArray a = read_npy(raster_path.string());
  if (a.shape.size() != 2 || !is_floating(a.dtype)) {
    throw core::FileError(raster_path.string(), "expected a 2-D float raster of ground heights, got " +
                                                    dtype_name(a.dtype) + " " + std::to_string(a.shape.size()) + "-D");
  }
  g.rows = a.shape[0];
  g.cols = a.shape[1];
  g.heights = a.to_float32();
  const std::vector<std::uint8_t> bytes = read_file_bytes(sim2_path.string());
  const nlohmann::json j = nlohmann::json::parse(bytes.begin(), bytes.end(), nullptr, false);
  const auto numbers = [&](const char* key, std::size_t n) {
    if (!j.is_object() || !j.contains(key) || !j[key].is_array() || j[key].size() != n) {
      throw core::FileError(sim2_path.string(), std::string("needs \"") + key + "\" as " + std::to_string(n) + " numbers");
    }
    std::vector<double> v;
    for (const auto& x : j[key]) {
      if (!x.is_number()) throw core::FileError(sim2_path.string(), std::string("\"") + key + "\" holds a non-number");
      v.push_back(x.get<double>());
    }
    return v;
  };
  const std::vector<double> rot = numbers("R", 4), shift = numbers("t", 2);
  if (!j.contains("s") || !j["s"].is_number() || !(j["s"].get<double>() > 0)) {
    throw core::FileError(sim2_path.string(), "needs a positive scale \"s\"");
  }
  g.rotation << rot[0], rot[1], rot[2], rot[3];
  g.translation << shift[0], shift[1];
  g.scale = j["s"].get<double>();
  return g;
}

core::PointCloud read_av2_sweep(const std::string& path, const ReadOptions& options) {
  const FeatherTable table = read_feather(path);
  const std::vector<float> x = table.floats("x"), y = table.floats("y"), z = table.floats("z");
  core::PointCloud cloud;
  cloud.xyz.resize(static_cast<Eigen::Index>(x.size()), 3);
  for (std::size_t i = 0; i < x.size(); ++i) {
    cloud.xyz(static_cast<Eigen::Index>(i), 0) = x[i];
    cloud.xyz(static_cast<Eigen::Index>(i), 1) = y[i];
    cloud.xyz(static_cast<Eigen::Index>(i), 2) = z[i];
  }
  if (table.has_column("intensity")) cloud.fields["intensity"] = table.floats("intensity");
  if (table.has_column("laser_number")) cloud.fields["ring"] = table.floats("laser_number");
  if (table.has_column("offset_ns")) {
    std::vector<double> offsets = table.numbers("offset_ns");
    auto& time = cloud.fields["time"];
    time.resize(offsets.size());
    for (std::size_t i = 0; i < offsets.size(); ++i) time[i] = static_cast<float>(offsets[i] * 1e-9);
  }
  return finish_cloud(std::move(cloud), path, "the x, y, z columns", options);
}

void label_from_cuboids(const LogAnnotations& annotations, std::int64_t t1, std::int64_t t2, core::FramePair& pair) {
  const Eigen::Index n = pair.pos1.rows();
  const Eigen::Matrix4d ego = *pair.ego_motion;
  core::Points flow(n, 3);
  std::vector<std::int32_t> valid(static_cast<std::size_t>(n), 1), foreground(static_cast<std::size_t>(n), 0),
      object(static_cast<std::size_t>(n), 0), category(static_cast<std::size_t>(n), -1);
  static const std::vector<Cuboid> kNone;
  const auto at1 = annotations.by_time.find(t1);
  const auto at2 = annotations.by_time.find(t2);
  const std::vector<Cuboid>& boxes1 = at1 == annotations.by_time.end() ? kNone : at1->second;
  const std::vector<Cuboid>& boxes2 = at2 == annotations.by_time.end() ? kNone : at2->second;
  struct Box {
    Eigen::Matrix4d box_from_ego;
    Eigen::Vector3d half;
    std::optional<Eigen::Matrix4d> motion;  // frame-1 ego coordinates -> frame-2 ego coordinates of its points
    std::int32_t track;
    std::int32_t category;
  };
  std::vector<Box> boxes;
  for (const Cuboid& c : boxes1) {
    Box b{inverse_rigid(c.ego_from_box), 0.5 * (c.size.array() + kCuboidExpansion).matrix(), std::nullopt, c.track,
          c.category};
    for (const Cuboid& later : boxes2) {
      if (later.track == c.track) b.motion = later.ego_from_box * b.box_from_ego;
    }
    boxes.push_back(b);
  }
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Vector3d p = pair.pos1.row(i).transpose().cast<double>();
    Eigen::Vector3d moved = ego.topLeftCorner<3, 3>() * p + ego.topRightCorner<3, 1>();
    for (const Box& b : boxes) {
      const Eigen::Vector3d q = b.box_from_ego.topLeftCorner<3, 3>() * p + b.box_from_ego.topRightCorner<3, 1>();
      if ((q.array().abs() > b.half.array()).any()) continue;
      const auto k = static_cast<std::size_t>(i);
      foreground[k] = 1;
      object[k] = b.track;
      category[k] = b.category;
      if (b.motion) {
        moved = b.motion->topLeftCorner<3, 3>() * p + b.motion->topRightCorner<3, 1>();
      } else {
        valid[k] = 0;  // the track ends here: its motion is unknown
      }
      break;
    }
    flow.row(i) = (moved - p).transpose().cast<float>();
  }
  pair.flow = std::move(flow);
  pair.labels["valid"] = std::move(valid);
  pair.labels["foreground"] = std::move(foreground);
  pair.labels["object_id"] = std::move(object);
  if (annotations.has_categories) pair.labels["av2_category"] = std::move(category);
}

}  // namespace sceneflow::io::detail
