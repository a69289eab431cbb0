#include "sceneflow/io/sweep_log.hpp"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <string_view>
#include <system_error>
#include <unordered_map>

#include "sceneflow/core/error.hpp"
#include "sceneflow/io/atomic_file.hpp"
#include "sceneflow/io/cloud_file.hpp"
#include "sceneflow/io/poses.hpp"
#include "sceneflow/io/raw_sweeps.hpp"
#include "sceneflow/io/sequence.hpp"
#include "sweep_log_detail.hpp"
#include "text_scanner.hpp"
#include "zstd_buffer.hpp"

namespace sceneflow::io {

namespace fs = std::filesystem;

LogFormat parse_log_format(const std::string& name, const std::string& option) {
  if (name == "av2") return LogFormat::kAv2;
  if (name == "nuscenes") return LogFormat::kNuscenes;
  if (name == "kitti") return LogFormat::kKitti;
  if (name == "sweeps") return LogFormat::kSweeps;
  throw core::Error(option + ": unknown log format '" + name + "' (av2, nuscenes, kitti or sweeps)");
}

std::string to_string(LogFormat format) {
  switch (format) {
    case LogFormat::kAv2: return "av2";
    case LogFormat::kNuscenes: return "nuscenes";
    case LogFormat::kKitti: return "kitti";
    case LogFormat::kSweeps: return "sweeps";
  }
  return "?";
}

std::string log_layouts_help() {
  return "logs are read in these layouts: av2 (sensors/lidar/*.feather), nuscenes (v1.0-*/sample_data.json), "
         "kitti (velodyne/*.bin or velodyne_points/data/*.bin), sweeps (a folder of sweep files, named with "
         "--format sweeps)";
}

namespace {

bool is_dir(const fs::path& p) {
  std::error_code ec;
  return fs::is_directory(p, ec);
}

// The nuScenes table folder of `directory`: the folder itself when it holds sample_data.json, else its one
// v1.0-* subfolder that does. Empty when there is none.
fs::path nuscenes_table_dir(const fs::path& directory, bool throw_on_several) {
  if (detail::is_file(directory / "sample_data.json")) return directory;
  std::vector<fs::path> found;
  std::error_code ec;
  for (fs::directory_iterator it(directory, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.rfind("v1.0", 0) == 0 && detail::is_file(it->path() / "sample_data.json")) found.push_back(it->path());
  }
  std::sort(found.begin(), found.end());
  if (found.size() > 1 && throw_on_several) {
    std::string names;
    for (const auto& f : found) names += (names.empty() ? "" : ", ") + f.filename().string();
    throw core::FileError(directory.string(), "holds several nuScenes table folders (" + names +
                                                  "): give the one to read as the log folder");
  }
  return found.empty() ? fs::path() : found.front();
}

}  // namespace

std::optional<LogFormat> detect_log_format(const std::string& directory) {
  const fs::path dir(directory);
  if (is_dir(dir / "sensors" / "lidar")) return LogFormat::kAv2;
  if (is_dir(dir / "velodyne") || is_dir(dir / "velodyne_points" / "data")) return LogFormat::kKitti;
  if (!nuscenes_table_dir(dir, false).empty()) return LogFormat::kNuscenes;
  return std::nullopt;
}

namespace {

// Regular files of `dir` whose name ends in `suffix`, or in `suffix` + ".zst", sorted by name.
std::vector<fs::path> files_ending_in(const fs::path& dir, const std::string& suffix) {
  std::vector<fs::path> files;
  std::error_code ec;
  fs::directory_iterator it(dir, ec);
  if (ec) throw core::FileError(dir.string(), "cannot list the folder: " + ec.message());
  for (fs::directory_iterator end; it != end; it.increment(ec)) {
    if (ec) throw core::FileError(dir.string(), "cannot list the folder: " + ec.message());
    const std::string name = detail::without_zstd_suffix(it->path().filename().string());
    if (name.size() > suffix.size() && name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0 &&
        detail::is_file(it->path())) {
      files.push_back(it->path());
    }
  }
  std::sort(files.begin(), files.end());
  return files;
}

std::string stem_of(const fs::path& path, const std::string& suffix) {
  const std::string name = detail::without_zstd_suffix(path.filename().string());
  return name.size() > suffix.size() ? name.substr(0, name.size() - suffix.size()) : name;
}

// The non-blank lines of a text file.
std::vector<std::string> read_lines(const fs::path& path) {
  const std::vector<std::uint8_t> bytes = read_file_bytes(path.string());
  detail::TextScanner scanner(bytes.data(), bytes.size());
  std::vector<std::string> lines;
  std::string_view line;
  while (scanner.next_line(line)) {
    if (line.find_first_not_of(" \t\r") == std::string_view::npos) continue;
    lines.emplace_back(line);
  }
  return lines;
}

// The numbers of one text line; every word must be a finite number.
std::vector<double> numbers_of(std::string_view line, const fs::path& path, std::size_t number) {
  std::vector<std::string_view> words;
  detail::split_words(line, words);
  std::vector<double> values;
  for (std::string_view w : words) {
    double v = 0;
    if (!detail::parse_double(w, v) || !std::isfinite(v)) {
      throw core::FileError(path.string(), "line " + std::to_string(number) + ": '" + detail::printable(w) +
                                               "' is not a finite number");
    }
    values.push_back(v);
  }
  return values;
}

std::optional<std::int64_t> nanoseconds(double seconds) {
  if (!std::isfinite(seconds) || std::abs(seconds) > 9e9) return std::nullopt;
  return static_cast<std::int64_t>(std::llround(seconds * 1e9));
}

// times.txt: one time in seconds per sweep.
void read_times(const fs::path& path, std::vector<LogSweep>& sweeps) {
  const std::vector<std::string> lines = read_lines(path);
  if (lines.size() != sweeps.size()) {
    throw core::FileError(path.string(), "has " + std::to_string(lines.size()) + " times for " +
                                             std::to_string(sweeps.size()) + " sweeps");
  }
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const std::vector<double> v = numbers_of(lines[i], path, i + 1);
    if (v.size() != 1) throw core::FileError(path.string(), "line " + std::to_string(i + 1) + ": expected one time in seconds");
    sweeps[i].timestamp_ns = nanoseconds(v[0]);
    if (!sweeps[i].timestamp_ns) throw core::FileError(path.string(), "line " + std::to_string(i + 1) + ": time out of range");
  }
}

void attach_poses(const fs::path& path, const std::vector<Eigen::Matrix4d>& poses, std::vector<LogSweep>& sweeps) {
  if (poses.size() != sweeps.size()) {
    throw core::FileError(path.string(), "has " + std::to_string(poses.size()) + " poses for " +
                                             std::to_string(sweeps.size()) + " sweeps");
  }
  for (std::size_t i = 0; i < poses.size(); ++i) sweeps[i].pose = poses[i];
}

// "key: numbers..." lines of a KITTI calibration file.
std::optional<std::vector<double>> calib_entry(const fs::path& path, const std::string& key) {
  const std::vector<std::string> lines = read_lines(path);
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const std::string& line = lines[i];
    const auto colon = line.find(':');
    if (colon == std::string::npos || line.substr(0, colon) != key) continue;
    return numbers_of(std::string_view(line).substr(colon + 1), path, i + 1);
  }
  return std::nullopt;
}

void check_rotation(const Eigen::Matrix4d& m, const fs::path& path, const std::string& what) {
  const Eigen::Matrix3d rot = m.topLeftCorner<3, 3>();
  if ((rot.transpose() * rot - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-3 || rot.determinant() <= 0) {
    throw core::FileError(path.string(), what + ": the 3x3 block is not a rotation");
  }
}

Eigen::Matrix4d rigid_from_rows(const std::vector<double>& v, const fs::path& path, const std::string& what) {
  if (v.size() != 12) throw core::FileError(path.string(), what + ": expected 12 numbers (a 3x4 transform)");
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) m(r, c) = v[static_cast<std::size_t>(r * 4 + c)];
  check_rotation(m, path, what);
  return m;
}

// --- KITTI ---------------------------------------------------------------------------------------------------

// Odometry sequence: velodyne/*.bin, poses (camera 0, world-from-camera) mapped to the LiDAR by calib.txt's Tr.
void index_kitti_odometry(const fs::path& dir, std::vector<LogSweep>& sweeps, std::vector<std::string>& notes) {
  for (const fs::path& p : files_ending_in(dir / "velodyne", ".bin")) sweeps.push_back({p.string(), stem_of(p, ".bin"), {}, {}});
  if (detail::is_file(dir / "times.txt")) read_times(dir / "times.txt", sweeps);
  fs::path poses_path = dir / "poses.txt";
  if (!detail::is_file(poses_path)) poses_path = dir.parent_path().parent_path() / "poses" / (dir.filename().string() + ".txt");
  if (!detail::is_file(poses_path)) {
    notes.push_back("no poses.txt (nor ../../poses/" + dir.filename().string() + ".txt): the log has no poses");
    return;
  }
  std::vector<Eigen::Matrix4d> poses = read_poses(poses_path.string());
  const fs::path calib = dir / "calib.txt";
  std::optional<std::vector<double>> tr;
  if (detail::is_file(calib)) tr = calib_entry(calib, "Tr");
  if (tr) {
    // The poses are camera 0's: world_from_velo = world_from_cam0 · cam0_from_velo.
    const Eigen::Matrix4d cam_from_velo = rigid_from_rows(*tr, calib, "Tr");
    for (Eigen::Matrix4d& pose : poses) pose = pose * cam_from_velo;
  } else {
    notes.push_back("no calib.txt with a Tr line: " + poses_path.string() + " is taken as the LiDAR's own poses");
  }
  attach_poses(poses_path, poses, sweeps);
}

// "2011-09-26 13:02:25.964389445" -> nanoseconds since 1970-01-01 (UTC).
std::optional<std::int64_t> parse_kitti_timestamp(std::string_view text) {
  int y = 0, mo = 0, d = 0, h = 0, mi = 0;
  double s = 0;
  const std::string copy(text);
  if (std::sscanf(copy.c_str(), "%d-%d-%d %d:%d:%lf", &y, &mo, &d, &h, &mi, &s) != 6) return std::nullopt;
  // Nanoseconds since 1970 fit int64 from 1677-09-21 to 2262-04-11: other years would overflow below.
  if (y < 1678 || y > 2261 || mo < 1 || mo > 12 || d < 1 || d > 31 || h < 0 || h > 23 || mi < 0 || mi > 59 ||
      !(s >= 0 && s < 61)) {
    return std::nullopt;
  }
  // Days from the civil date (proleptic Gregorian), Howard Hinnant's algorithm.
  const int yy = y - (mo <= 2);
  const int era = (yy >= 0 ? yy : yy - 399) / 400;
  const int yoe = yy - era * 400;
  const int doy = (153 * (mo + (mo > 2 ? -3 : 9)) + 2) / 5 + d - 1;
  const int doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
  const std::int64_t days = static_cast<std::int64_t>(era) * 146097 + doe - 719468;
  const std::int64_t whole = days * 86400 + h * 3600 + mi * 60;
  return whole * 1000000000LL + static_cast<std::int64_t>(std::llround(s * 1e9));
}

// Raw drive: velodyne_points/data/*.bin, timestamps.txt, oxts/data/*.txt (GPS/IMU: lat lon alt roll pitch yaw ...)
// turned into poses as the KITTI devkit does (Mercator with the first frame's latitude for the scale), mapped to
// the LiDAR by calib_imu_to_velo.txt.
void index_kitti_raw(const fs::path& dir, std::vector<LogSweep>& sweeps, std::vector<std::string>& notes) {
  const fs::path data = dir / "velodyne_points" / "data";
  for (const fs::path& p : files_ending_in(data, ".bin")) sweeps.push_back({p.string(), stem_of(p, ".bin"), {}, {}});
  const fs::path stamps = dir / "velodyne_points" / "timestamps.txt";
  if (detail::is_file(stamps)) {
    const std::vector<std::string> lines = read_lines(stamps);
    if (lines.size() != sweeps.size()) {
      throw core::FileError(stamps.string(), "has " + std::to_string(lines.size()) + " timestamps for " +
                                                 std::to_string(sweeps.size()) + " sweeps");
    }
    for (std::size_t i = 0; i < lines.size(); ++i) {
      sweeps[i].timestamp_ns = parse_kitti_timestamp(lines[i]);
      if (!sweeps[i].timestamp_ns) {
        throw core::FileError(stamps.string(), "line " + std::to_string(i + 1) + ": '" + detail::printable(lines[i]) +
                                                   "' is not a timestamp like 2011-09-26 13:02:25.964389445");
      }
    }
  }
  const fs::path oxts_dir = dir / "oxts" / "data";
  if (!is_dir(oxts_dir)) {
    notes.push_back("no oxts/data folder: the log has no poses");
    return;
  }
  fs::path calib = dir / "calib_imu_to_velo.txt";
  if (!detail::is_file(calib)) calib = dir.parent_path() / "calib_imu_to_velo.txt";
  if (!detail::is_file(calib)) {
    notes.push_back("no calib_imu_to_velo.txt here or one folder up: the GPS/IMU poses cannot be moved to the "
                    "LiDAR, so the log has no poses");
    return;
  }
  const auto r = calib_entry(calib, "R");
  const auto t = calib_entry(calib, "T");
  if (!r || r->size() != 9 || !t || t->size() != 3) {
    throw core::FileError(calib.string(), "needs an 'R:' line of 9 numbers and a 'T:' line of 3");
  }
  Eigen::Matrix4d velo_from_imu = Eigen::Matrix4d::Identity();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) velo_from_imu(i, j) = (*r)[static_cast<std::size_t>(i * 3 + j)];
    velo_from_imu(i, 3) = (*t)[static_cast<std::size_t>(i)];
  }
  check_rotation(velo_from_imu, calib, "R");
  const Eigen::Matrix4d imu_from_velo = detail::inverse_rigid(velo_from_imu);

  const std::vector<fs::path> oxts = files_ending_in(oxts_dir, ".txt");
  if (oxts.size() != sweeps.size()) {
    throw core::FileError(oxts_dir.string(), "has " + std::to_string(oxts.size()) + " oxts files for " +
                                                 std::to_string(sweeps.size()) + " sweeps");
  }
  constexpr double kEarthRadius = 6378137.0;
  constexpr double kPi = 3.14159265358979323846;
  double scale = 0;
  for (std::size_t i = 0; i < oxts.size(); ++i) {
    const std::vector<std::string> lines = read_lines(oxts[i]);
    if (lines.empty()) throw core::FileError(oxts[i].string(), "is empty");
    const std::vector<double> v = numbers_of(lines[0], oxts[i], 1);
    if (v.size() < 6) throw core::FileError(oxts[i].string(), "expected lat lon alt roll pitch yaw ... (30 numbers)");
    const double lat = v[0], lon = v[1], alt = v[2], roll = v[3], pitch = v[4], yaw = v[5];
    if (std::abs(lat) >= 90) throw core::FileError(oxts[i].string(), "latitude out of range");
    if (std::abs(lon) > 180) throw core::FileError(oxts[i].string(), "longitude out of range");
    if (i == 0) scale = std::cos(lat * kPi / 180.0);
    Eigen::Matrix4d world_from_imu = Eigen::Matrix4d::Identity();
    world_from_imu(0, 3) = scale * lon * kPi * kEarthRadius / 180.0;
    world_from_imu(1, 3) = scale * kEarthRadius * std::log(std::tan((90.0 + lat) * kPi / 360.0));
    world_from_imu(2, 3) = alt;
    world_from_imu.topLeftCorner<3, 3>() = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                                            Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                                            Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
                                               .toRotationMatrix();
    sweeps[i].pose = world_from_imu * imu_from_velo;
  }
  // Far from the origin of the Mercator frame the translations are large; relative motions stay exact in double.
}

// --- plain sweeps ----------------------------------------------------------------------------------------------

void index_sweeps(const fs::path& dir, const ReadOptions& options, std::vector<LogSweep>& sweeps) {
  const SweepSequence sequence(dir.string(), options);
  for (const std::string& p : sequence.paths()) {
    std::string name = detail::without_zstd_suffix(fs::path(p).filename().string());
    for (const std::string& ext : supported_cloud_extensions()) {
      if (name.size() > ext.size() && name.compare(name.size() - ext.size(), ext.size(), ext) == 0) {
        name = name.substr(0, name.size() - ext.size());
        break;
      }
    }
    sweeps.push_back({p, name, {}, {}});
  }
  if (detail::is_file(dir / "poses.txt")) attach_poses(dir / "poses.txt", read_poses((dir / "poses.txt").string()), sweeps);
  if (detail::is_file(dir / "times.txt")) read_times(dir / "times.txt", sweeps);
}

// --- nuScenes --------------------------------------------------------------------------------------------------

using Json = nlohmann::json;

Json read_table(const fs::path& path) {
  const std::vector<std::uint8_t> bytes = read_file_bytes(path.string());
  Json table;
  try {
    table = Json::parse(bytes.begin(), bytes.end());
  } catch (const Json::exception& e) {
    throw core::FileError(path.string(), "invalid JSON: " + std::string(e.what()));
  }
  if (!table.is_array()) throw core::FileError(path.string(), "expected a JSON array of records");
  return table;
}

const Json& member(const Json& record, const char* key, const fs::path& path) {
  if (!record.is_object() || !record.contains(key)) {
    throw core::FileError(path.string(), std::string("a record has no '") + key + "'");
  }
  return record[key];
}

std::string string_member(const Json& record, const char* key, const fs::path& path) {
  const Json& v = member(record, key, path);
  if (!v.is_string()) throw core::FileError(path.string(), std::string("'") + key + "' is not a string");
  return v.get<std::string>();
}

std::vector<double> numbers_member(const Json& record, const char* key, std::size_t count, const fs::path& path) {
  const Json& v = member(record, key, path);
  if (!v.is_array() || v.size() != count) {
    throw core::FileError(path.string(), std::string("'") + key + "' is not an array of " + std::to_string(count) + " numbers");
  }
  std::vector<double> out;
  for (const Json& x : v) {
    if (!x.is_number() || !std::isfinite(x.get<double>())) {
      throw core::FileError(path.string(), std::string("'") + key + "' holds a value that is not a finite number");
    }
    out.push_back(x.get<double>());
  }
  return out;
}

// translation [x y z] + rotation [w x y z] of a nuScenes record.
Eigen::Matrix4d record_pose(const Json& record, const fs::path& path) {
  const std::vector<double> t = numbers_member(record, "translation", 3, path);
  const std::vector<double> q = numbers_member(record, "rotation", 4, path);
  if (std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]) < 1e-6) {
    throw core::FileError(path.string(), "a rotation quaternion is zero");
  }
  return detail::rigid_from_quaternion(q[0], q[1], q[2], q[3], t[0], t[1], t[2]);
}

struct NuscenesTables {
  fs::path dataroot;
  fs::path tables;
};

NuscenesTables find_nuscenes(const fs::path& dir) {
  const fs::path tables = nuscenes_table_dir(dir, true);
  if (tables.empty()) throw core::FileError(dir.string(), "holds no nuScenes table folder (v1.0-*/sample_data.json)");
  return {tables == dir ? dir.parent_path() : dir, tables};
}

void index_nuscenes(const fs::path& dir, const std::string& scene_name, std::vector<LogSweep>& sweeps,
                    std::vector<std::string>& notes) {
  const NuscenesTables where = find_nuscenes(dir);
  const fs::path scene_path = where.tables / "scene.json";
  const Json scenes = read_table(scene_path);
  std::string scene_token;
  std::vector<std::string> names;
  for (const Json& s : scenes) {
    names.push_back(string_member(s, "name", scene_path));
    if (scene_name.empty() ? scenes.size() == 1 : names.back() == scene_name) scene_token = string_member(s, "token", scene_path);
  }
  if (scene_token.empty()) {
    std::string list;
    for (std::size_t i = 0; i < names.size() && i < 5; ++i) list += (i ? ", " : "") + names[i];
    if (names.size() > 5) list += ", ...";
    throw core::FileError(scene_path.string(), scene_name.empty()
                                                   ? "holds " + std::to_string(names.size()) + " scenes: name one (" + list + ")"
                                                   : "has no scene '" + scene_name + "' (" + list + ")");
  }

  std::set<std::string> samples;
  const fs::path sample_path = where.tables / "sample.json";
  for (const Json& s : read_table(sample_path)) {
    if (string_member(s, "scene_token", sample_path) == scene_token) samples.insert(string_member(s, "token", sample_path));
  }
  std::set<std::string> lidar_sensors;
  const fs::path sensor_path = where.tables / "sensor.json";
  for (const Json& s : read_table(sensor_path)) {
    if (string_member(s, "channel", sensor_path) == "LIDAR_TOP") lidar_sensors.insert(string_member(s, "token", sensor_path));
  }
  std::unordered_map<std::string, Eigen::Matrix4d> ego_from_sensor;
  const fs::path calib_path = where.tables / "calibrated_sensor.json";
  for (const Json& c : read_table(calib_path)) {
    if (lidar_sensors.count(string_member(c, "sensor_token", calib_path))) {
      ego_from_sensor.emplace(string_member(c, "token", calib_path), record_pose(c, calib_path));
    }
  }
  const fs::path data_path = where.tables / "sample_data.json";
  struct Entry {
    std::int64_t time_us;
    std::string file, ego_pose, calibration;
  };
  std::vector<Entry> entries;
  for (const Json& d : read_table(data_path)) {
    const std::string calibration = string_member(d, "calibrated_sensor_token", data_path);
    if (!ego_from_sensor.count(calibration) || !samples.count(string_member(d, "sample_token", data_path))) continue;
    const Json& time = member(d, "timestamp", data_path);
    if (!time.is_number_integer()) throw core::FileError(data_path.string(), "'timestamp' is not an integer");
    // Microseconds, kept as nanoseconds (int64) below.
    constexpr std::int64_t kMaxMicroseconds = std::numeric_limits<std::int64_t>::max() / 1000;
    if (time.is_number_unsigned() ? time.get<std::uint64_t>() > static_cast<std::uint64_t>(kMaxMicroseconds)
                                  : time.get<std::int64_t>() > kMaxMicroseconds || time.get<std::int64_t>() < -kMaxMicroseconds) {
      throw core::FileError(data_path.string(), "'timestamp' " + time.dump() + " is out of range (microseconds)");
    }
    entries.push_back({time.get<std::int64_t>(), string_member(d, "filename", data_path),
                       string_member(d, "ego_pose_token", data_path), calibration});
  }
  std::sort(entries.begin(), entries.end(), [](const Entry& a, const Entry& b) { return a.time_us < b.time_us; });
  std::unordered_map<std::string, Eigen::Matrix4d> world_from_ego;
  {
    std::set<std::string> wanted;
    for (const Entry& e : entries) wanted.insert(e.ego_pose);
    const fs::path pose_path = where.tables / "ego_pose.json";
    for (const Json& p : read_table(pose_path)) {
      const std::string token = string_member(p, "token", pose_path);
      if (wanted.count(token)) world_from_ego.emplace(token, record_pose(p, pose_path));
    }
  }
  std::int64_t missing = 0;
  for (const Entry& e : entries) {
    const fs::path file = where.dataroot / e.file;
    if (!detail::is_file(file)) {
      ++missing;
      continue;
    }
    const auto ego = world_from_ego.find(e.ego_pose);
    if (ego == world_from_ego.end()) throw core::FileError(data_path.string(), "ego pose " + e.ego_pose + " is not in ego_pose.json");
    LogSweep sweep{file.string(), stem_of(file, ".pcd.bin"), e.time_us * 1000, ego->second * ego_from_sensor.at(e.calibration)};
    sweeps.push_back(std::move(sweep));
  }
  if (missing > 0) {
    notes.push_back(std::to_string(missing) + " LIDAR_TOP sweeps listed in the tables are not on disk under " +
                    where.dataroot.string() + ": skipped");
  }
}

}  // namespace

std::vector<std::string> nuscenes_scenes(const std::string& dataroot) {
  const NuscenesTables where = find_nuscenes(dataroot);
  const fs::path scene_path = where.tables / "scene.json";
  std::vector<std::string> names;
  for (const Json& s : read_table(scene_path)) names.push_back(string_member(s, "name", scene_path));
  return names;
}

SweepLog::SweepLog(std::string directory, LogFormat format, ReadOptions options, std::string scene)
    : directory_(std::move(directory)), format_(format), options_(options) {
  const fs::path dir(directory_);
  if (!is_dir(dir)) throw core::FileError(directory_, fs::exists(dir) ? "is not a folder" : "no such folder");
  switch (format_) {
    case LogFormat::kKitti:
      if (is_dir(dir / "velodyne")) {
        index_kitti_odometry(dir, sweeps_, notes_);
      } else if (is_dir(dir / "velodyne_points" / "data")) {
        index_kitti_raw(dir, sweeps_, notes_);
      } else {
        throw core::FileError(directory_, "is not a KITTI log (no velodyne/ or velodyne_points/data/ folder)");
      }
      break;
    case LogFormat::kSweeps:
      index_sweeps(dir, options_, sweeps_);
      break;
    case LogFormat::kNuscenes:
      index_nuscenes(dir, scene, sweeps_, notes_);
      break;
    case LogFormat::kAv2: {
      detail::Av2Index index = detail::read_av2_index(directory_);
      sweeps_ = std::move(index.sweeps);
      notes_ = std::move(index.notes);
      annotations_ = std::move(index.annotations);
      break;
    }
  }
  if (sweeps_.size() < 2) {
    throw core::FileError(directory_, "holds " + std::to_string(sweeps_.size()) + " " + to_string(format_) +
                                          " sweeps; a log needs at least 2");
  }
  for (std::size_t i = 1; i < sweeps_.size(); ++i) {
    if (sweeps_[i].timestamp_ns && sweeps_[i - 1].timestamp_ns && *sweeps_[i].timestamp_ns <= *sweeps_[i - 1].timestamp_ns) {
      throw core::FileError(sweeps_[i].path, "its time is not after the previous sweep's (" + sweeps_[i - 1].path + ")");
    }
  }
}

SweepLog::~SweepLog() = default;
SweepLog::SweepLog(SweepLog&&) noexcept = default;
SweepLog& SweepLog::operator=(SweepLog&&) noexcept = default;

bool SweepLog::has_poses() const {
  return std::all_of(sweeps_.begin(), sweeps_.end(), [](const LogSweep& s) { return s.pose.has_value(); });
}

core::PointCloud SweepLog::sweep(std::int64_t i) const {
  if (i < 0 || i >= size()) {
    throw core::FileError(directory_, "sweep index " + std::to_string(i) + " is out of range (" + std::to_string(size()) + " sweeps)");
  }
  const std::string& path = sweeps_[static_cast<std::size_t>(i)].path;
  switch (format_) {
    case LogFormat::kKitti: return read_kitti_bin(path, options_);
    case LogFormat::kNuscenes: return read_nuscenes_bin(path, options_);
    case LogFormat::kAv2: return detail::read_av2_sweep(path, options_);
    case LogFormat::kSweeps: break;
  }
  return read_cloud(path, options_);
}

core::FramePair SweepLog::pair(std::int64_t i) const {
  if (i < 0 || i >= num_pairs()) {
    throw core::FileError(directory_, "pair index " + std::to_string(i) + " is out of range (" + std::to_string(num_pairs()) + " pairs)");
  }
  const LogSweep& a = sweeps_[static_cast<std::size_t>(i)];
  const LogSweep& b = sweeps_[static_cast<std::size_t>(i + 1)];
  core::FramePair pair;
  pair.pos1 = sweep(i).xyz;
  pair.pos2 = sweep(i + 1).xyz;
  if (a.pose && b.pose) pair.ego_motion = relative_motion(*a.pose, *b.pose);
  if (a.timestamp_ns && b.timestamp_ns) {
    // b is after a (checked when the log was read), but the difference of two int64 can exceed int64: subtract
    // in uint64, where it is exact.
    const std::uint64_t ns = static_cast<std::uint64_t>(*b.timestamp_ns) - static_cast<std::uint64_t>(*a.timestamp_ns);
    pair.dt = static_cast<double>(ns) * 1e-9;
  }
  if (annotations_ && annotations_->has_cuboids && a.timestamp_ns && b.timestamp_ns && pair.ego_motion) {
    detail::label_from_cuboids(*annotations_, *a.timestamp_ns, *b.timestamp_ns, pair);
  }
  if (annotations_ && annotations_->ground && a.pose && b.pose) {
    pair.labels["ground"] = annotations_->ground->ground(pair.pos1, *a.pose);
    pair.labels2["ground"] = annotations_->ground->ground(pair.pos2, *b.pose);
  }
  return pair;
}

}  // namespace sceneflow::io
