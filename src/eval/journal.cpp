#include "sceneflow/eval/journal.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <utility>

#include "sceneflow/core/error.hpp"
#include "sceneflow/io/atomic_file.hpp"

namespace sceneflow::eval {
namespace {

nlohmann::json sums_json(const metrics::FlowErrorSums& s) {
  return nlohmann::json::array({s.count, s.epe_sum, s.acc_strict, s.acc_relaxed, s.outliers});
}

metrics::FlowErrorSums sums_from(const nlohmann::json& j) {
  if (!j.is_array() || j.size() != 5) throw core::Error("a sum is not [count, epe_sum, acc05, acc10, outliers]");
  metrics::FlowErrorSums s;
  s.count = j[0].get<std::int64_t>();
  s.epe_sum = j[1].get<double>();
  s.acc_strict = j[2].get<std::int64_t>();
  s.acc_relaxed = j[3].get<std::int64_t>();
  s.outliers = j[4].get<std::int64_t>();
  if (s.count < 0 || s.acc_strict < 0 || s.acc_relaxed < 0 || s.outliers < 0 || s.acc_strict > s.count ||
      s.acc_relaxed > s.count || s.outliers > s.count || !(s.epe_sum >= 0)) {
    throw core::Error("a sum holds impossible counts");
  }
  return s;
}

nlohmann::json three_way_json(const ThreeWaySums& s) {
  return nlohmann::json::array({sums_json(s.foreground_dynamic), sums_json(s.foreground_static),
                                sums_json(s.background_static), sums_json(s.background_dynamic)});
}

ThreeWaySums three_way_from(const nlohmann::json& j) {
  if (!j.is_array() || j.size() != 4) throw core::Error("a three-way sum does not have its four categories");
  ThreeWaySums s;
  s.foreground_dynamic = sums_from(j[0]);
  s.foreground_static = sums_from(j[1]);
  s.background_static = sums_from(j[2]);
  s.background_dynamic = sums_from(j[3]);
  return s;
}

// The cells as [count, error sum, speed sum] per bucket, then the three-way pair, per meta-class.
nlohmann::json bucketed_json(const BucketedSums& s) {
  nlohmann::json classes = nlohmann::json::array();
  for (std::size_t c = 0; c < kMetaClassCount; ++c) {
    nlohmann::json cells = nlohmann::json::array();
    for (const BucketCell& cell : s.cells[c]) cells.push_back({cell.count, cell.error_sum, cell.speed_sum});
    for (const BucketCell& cell : s.three_way[c]) cells.push_back({cell.count, cell.error_sum, cell.speed_sum});
    classes.push_back(cells);
  }
  return classes;
}

BucketCell cell_from(const nlohmann::json& j) {
  if (!j.is_array() || j.size() != 3) throw core::Error("a bucket is not [count, error sum, speed sum]");
  BucketCell cell{j[0].get<std::int64_t>(), j[1].get<double>(), j[2].get<double>()};
  if (cell.count < 0 || !(cell.error_sum >= 0) || !(cell.speed_sum >= 0)) {
    throw core::Error("a bucket holds impossible sums");
  }
  return cell;
}

BucketedSums bucketed_from(const nlohmann::json& j, std::size_t buckets) {
  if (!j.is_array() || j.size() != kMetaClassCount) throw core::Error("a bucketed sum does not have its classes");
  BucketedSums s(buckets);
  for (std::size_t c = 0; c < kMetaClassCount; ++c) {
    if (!j[c].is_array() || j[c].size() != buckets + 2) {
      throw core::Error("the speed buckets are not the ones this version scores");
    }
    for (std::size_t b = 0; b < buckets; ++b) s.cells[c][b] = cell_from(j[c][b]);
    for (std::size_t d = 0; d < 2; ++d) s.three_way[c][d] = cell_from(j[c][buckets + d]);
  }
  return s;
}

nlohmann::json distances_json(const std::vector<DistanceSums>& bands) {
  nlohmann::json j = nlohmann::json::array();
  for (const DistanceSums& b : bands) j.push_back({b.count, b.sum});
  return j;
}

std::vector<DistanceSums> distances_from(const nlohmann::json& j) {
  if (!j.is_array()) throw core::Error("label-free sums are not a list of bands");
  std::vector<DistanceSums> bands;
  for (const nlohmann::json& b : j) {
    if (!b.is_array() || b.size() != 2) throw core::Error("a label-free band is not [count, sum]");
    DistanceSums d{b[0].get<std::int64_t>(), b[1].get<double>()};
    if (d.count < 0 || !(d.sum >= 0)) throw core::Error("a label-free band holds impossible sums");
    bands.push_back(d);
  }
  return bands;
}

MotionSource motion_from(const std::string& name) {
  for (MotionSource m : {MotionSource::kNone, MotionSource::kLabels, MotionSource::kEgoResidual}) {
    if (to_string(m) == name) return m;
  }
  throw core::Error("unknown motion source '" + name + "'");
}

JournalRecord record_from(const nlohmann::json& j, std::size_t methods) {
  JournalRecord r;
  r.file = j.at("file").get<std::string>();
  const nlohmann::json& scores = j.at("scores");
  if (!scores.is_array() || scores.size() != methods) throw core::Error("it does not score every method");
  for (const nlohmann::json& s : scores) {
    r.scenes.push_back(scene_from_json(s.at("scene")));
    r.seconds.push_back(s.at("seconds").get<double>());
  }
  return r;
}

[[noreturn]] void write_failed(const std::string& path) {
  throw core::FileError(path, std::string("write failed: ") + std::strerror(errno));
}

}  // namespace

nlohmann::json scene_to_json(const SceneResult& scene) {
  nlohmann::json j = {{"name", scene.name},
                      {"motion", to_string(scene.motion)},
                      {"all", sums_json(scene.all)},
                      {"moving", sums_json(scene.moving)},
                      {"static", sums_json(scene.statics)}};
  if (scene.three_way) j["three_way"] = {three_way_json(scene.three_way->full), three_way_json(scene.three_way->close)};
  if (!scene.moving_by_motion.empty()) {
    nlohmann::json bins = nlohmann::json::array();
    for (const auto& b : scene.moving_by_motion) bins.push_back(sums_json(b));
    j["moving_by_motion"] = bins;
  }
  if (scene.bucketed) j["bucketed"] = bucketed_json(*scene.bucketed);
  if (scene.label_free) {
    j["label_free"] = {distances_json(scene.label_free->next_sweep), distances_json(scene.label_free->cycle),
                       distances_json(scene.label_free->static_consistency)};
  }
  if (scene.ego) j["ego_motion"] = ego_check_to_json(*scene.ego);
  return j;
}

SceneResult scene_from_json(const nlohmann::json& j) {
  try {
    SceneResult s;
    s.name = j.at("name").get<std::string>();
    s.motion = motion_from(j.at("motion").get<std::string>());
    s.all = sums_from(j.at("all"));
    s.moving = sums_from(j.at("moving"));
    s.statics = sums_from(j.at("static"));
    if (j.contains("three_way")) {
      const nlohmann::json& t = j["three_way"];
      if (!t.is_array() || t.size() != 2) throw core::Error("a three-way result does not have its two ranges");
      s.three_way = ThreeWayResult{three_way_from(t[0]), three_way_from(t[1])};
    }
    if (j.contains("moving_by_motion")) {
      const nlohmann::json& bins = j["moving_by_motion"];
      if (!bins.is_array() || bins.size() != kObjectMotionBinEdges.size()) {
        throw core::Error("the moving points' motion bins are not the ones this version scores");
      }
      for (const nlohmann::json& b : bins) s.moving_by_motion.push_back(sums_from(b));
    }
    if (j.contains("bucketed")) s.bucketed = bucketed_from(j["bucketed"], BucketedOptions{}.edges().size());
    if (j.contains("label_free")) {
      const nlohmann::json& l = j["label_free"];
      if (!l.is_array() || l.size() != 3) {
        throw core::Error("a label-free record is not [next sweep, cycle, static consistency]");
      }
      s.label_free = LabelFreeSums{distances_from(l[0]), distances_from(l[1]), distances_from(l[2])};
    }
    if (j.contains("ego_motion")) s.ego = ego_check_from_json(j["ego_motion"]);
    return s;
  } catch (const nlohmann::json::exception& e) {
    throw core::Error(std::string("malformed scene record: ") + e.what());
  }
}

EvalJournal::EvalJournal(std::string path, nlohmann::json header) : path_(std::move(path)) {
  header["sceneflow_eval_journal"] = 1;
  std::error_code ec;
  if (!std::filesystem::exists(path_, ec)) {
    const std::string text = header.dump() + "\n";
    io::write_file_atomically(path_, std::vector<std::uint8_t>(text.begin(), text.end()));
    return;
  }
  const std::vector<std::uint8_t> bytes = io::read_file_bytes(path_);
  const std::string text(bytes.begin(), bytes.end());
  std::size_t start = 0, line = 0, kept = 0;
  while (start < text.size()) {
    const std::size_t end = text.find('\n', start);
    ++line;
    if (end == std::string::npos) break;  // torn by a kill mid-write: dropped below
    const std::string_view content(text.data() + start, end - start);
    nlohmann::json j = nlohmann::json::parse(content, nullptr, /*allow_exceptions=*/false);
    if (j.is_discarded()) {
      throw core::FileError(path_, "line " + std::to_string(line) + " is not JSON: not a journal of eval, or damaged");
    }
    if (line == 1) {
      if (j != header) {
        throw core::FileError(path_,
                              "was written by an eval run with other pairs, methods or options; give a new "
                              "--journal file (or delete this one) to start afresh");
      }
    } else {
      try {
        records_.push_back(record_from(j, header.at("methods").size()));
      } catch (const std::exception& e) {
        throw core::FileError(path_, "line " + std::to_string(line) + " is not a pair record: " + e.what());
      }
    }
    start = end + 1;
    kept = start;
  }
  if (kept == 0) throw core::FileError(path_, "has no header line: not a journal of eval, or damaged");
  if (kept < text.size()) {  // rewrite without the torn tail so that appends start on a fresh line
    io::write_file_atomically(path_, std::vector<std::uint8_t>(bytes.begin(), bytes.begin() + kept));
  }
}

void EvalJournal::append(JournalRecord record) {
  nlohmann::json scores = nlohmann::json::array();
  for (std::size_t i = 0; i < record.scenes.size(); ++i) {
    scores.push_back({{"scene", scene_to_json(record.scenes[i])}, {"seconds", record.seconds.at(i)}});
  }
  const std::string line = nlohmann::json({{"file", record.file}, {"scores", scores}}).dump() + "\n";
  const int fd = ::open(path_.c_str(), O_WRONLY | O_APPEND | O_CLOEXEC);
  if (fd < 0) throw core::FileError(path_, std::string("cannot open for appending: ") + std::strerror(errno));
  std::size_t done = 0;
  while (done < line.size()) {
    const ssize_t n = ::write(fd, line.data() + done, line.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int saved = errno;
      ::close(fd);
      errno = saved;
      write_failed(path_);
    }
    done += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0) {
    const int saved = errno;
    ::close(fd);
    errno = saved;
    write_failed(path_);
  }
  if (::close(fd) != 0) write_failed(path_);
  records_.push_back(std::move(record));
}

}  // namespace sceneflow::eval
