#pragma once
// Shared by the driving-log fuzzers (kitti_log, nuscenes_log, av2_log): the log readers take a folder, so each
// input is written as files of a small log under a per-process scratch folder, the log is opened and every
// sweep and pair is read. core::FileError (with a one-line message) is the expected failure; any other exception,
// a crash, a sanitizer report or a broken promise of a successful read (checked here) is a finding.

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "sceneflow/core/error.hpp"
#include "sceneflow/io/sweep_log.hpp"

namespace sceneflow::fuzz {

namespace fs = std::filesystem;

/// Separates the files of one input ("poses.txt bytes" kPartSeparator "calib.txt bytes" ...).
inline constexpr std::string_view kPartSeparator = "\n=====\n";

/// `bytes` cut at the first max_parts - 1 separators; fewer pieces when there are fewer separators (a missing
/// piece is a file the log does not have; an empty one is an empty file).
inline std::vector<std::string_view> split_parts(std::string_view bytes, std::size_t max_parts) {
  std::vector<std::string_view> parts;
  while (parts.size() + 1 < max_parts) {
    const std::size_t at = bytes.find(kPartSeparator);
    if (at == std::string_view::npos) break;
    parts.push_back(bytes.substr(0, at));
    bytes.remove_prefix(at + kPartSeparator.size());
  }
  parts.push_back(bytes);
  return parts;
}

/// SCENEFLOW_FUZZ_VERBOSE=1 prints what each input reads to (for running a target on its seeds or a finding).
inline bool verbose() {
  static const bool on = std::getenv("SCENEFLOW_FUZZ_VERBOSE") != nullptr;
  return on;
}

[[noreturn]] inline void finding(const std::string& what) {
  std::fprintf(stderr, "log fuzzer: %s\n", what.c_str());
  std::abort();
}

inline void check(bool ok, const char* what) {
  if (!ok) finding(std::string("broken promise: ") + what);
}

namespace detail {
inline fs::path& scratch_root() {
  static fs::path root;
  return root;
}
inline void remove_scratch() {
  std::error_code ec;
  if (!scratch_root().empty()) fs::remove_all(scratch_root(), ec);
}
}  // namespace detail

/// An empty folder of this process (/dev/shm/sceneflow_fuzz_<pid>, tmpfs, or under the temp folder), emptied
/// again on every call and removed at exit.
inline const fs::path& fresh_scratch_dir() {
  fs::path& root = detail::scratch_root();
  if (root.empty()) {
    std::error_code ec;
    const fs::path base = fs::is_directory("/dev/shm", ec) ? fs::path("/dev/shm") : fs::temp_directory_path();
    root = base / ("sceneflow_fuzz_" + std::to_string(::getpid()));
    std::atexit(detail::remove_scratch);
  }
  std::error_code ec;
  fs::remove_all(root, ec);
  if (ec || !fs::create_directories(root, ec)) finding("cannot make the scratch folder " + root.string());
  return root;
}

/// Writes `bytes` to `path`, making its folders.
inline void put_file(const fs::path& path, std::string_view bytes) {
  std::error_code ec;
  fs::create_directories(path.parent_path(), ec);
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) finding("cannot write " + path.string());
  if (!bytes.empty() && std::fwrite(bytes.data(), 1, bytes.size(), f) != bytes.size()) finding("cannot write " + path.string());
  std::fclose(f);
}

inline void put_file(const fs::path& path, const void* data, std::size_t size) {
  put_file(path, std::string_view(static_cast<const char*>(data), size));
}

/// Runs `f`; false when it throws core::FileError (whose message must be one line naming a file).
template <typename F>
bool attempt(F&& f) {
  try {
    f();
    return true;
  } catch (const core::FileError& e) {
    const std::string what = e.what();
    if (verbose()) std::fprintf(stderr, "  FileError: %s\n", what.c_str());
    if (what.find('\n') != std::string::npos) finding("FileError message spans several lines: " + what);
    if (e.path().empty()) finding("FileError names no file: " + what);
    return false;
  }
}

/// Opens the log in `directory` and reads every sweep and pair, checking what a successful read promises.
inline void read_whole_log(const std::string& directory, io::LogFormat format, const io::ReadOptions& options,
                           const std::string& scene = {}) {
  std::optional<io::SweepLog> log;
  if (!attempt([&] { log.emplace(directory, format, options, scene); })) return;
  if (verbose()) {
    std::fprintf(stderr, "  log of %lld sweeps, poses: %s, notes: %zu\n", static_cast<long long>(log->size()),
                 log->has_poses() ? "yes" : "no", log->notes().size());
  }
  check(log->size() >= 2, "a log has at least 2 sweeps");
  check(log->num_pairs() == log->size() - 1, "num_pairs() == size() - 1");
  const std::vector<io::LogSweep>& sweeps = log->sweeps();
  for (std::size_t i = 0; i < sweeps.size(); ++i) {
    check(!sweeps[i].path.empty() && !sweeps[i].name.empty(), "every sweep has a path and a name");
    if (sweeps[i].pose) check(sweeps[i].pose->allFinite(), "poses are finite");
    if (i > 0 && sweeps[i].timestamp_ns && sweeps[i - 1].timestamp_ns) {
      check(*sweeps[i].timestamp_ns > *sweeps[i - 1].timestamp_ns, "timestamps increase");
    }
  }
  for (std::int64_t i = 0; i < log->size(); ++i) {
    attempt([&] {
      const core::PointCloud cloud = log->sweep(i);
      check(cloud.size() > 0, "a sweep has points");
      check(cloud.xyz.allFinite(), "sweep coordinates are finite");
      for (const auto& [name, values] : cloud.fields) {
        check(static_cast<std::int64_t>(values.size()) == cloud.size(), "a field has one value per point");
      }
    });
  }
  for (std::int64_t i = 0; i < log->num_pairs(); ++i) {
    attempt([&] {
      const core::FramePair pair = log->pair(i);
      if (verbose()) {
        std::fprintf(stderr, "  pair %lld: %lld -> %lld points, ego motion: %s, dt: %g, flow: %s\n",
                     static_cast<long long>(i), static_cast<long long>(pair.pos1.rows()),
                     static_cast<long long>(pair.pos2.rows()), pair.ego_motion ? "yes" : "no",
                     pair.dt ? *pair.dt : -1.0, pair.flow ? "yes" : "no");
      }
      check(pair.pos1.rows() > 0 && pair.pos2.rows() > 0, "both frames of a pair have points");
      if (pair.dt) check(std::isfinite(*pair.dt) && *pair.dt > 0, "dt is finite and positive");
      if (pair.flow) check(pair.flow->rows() == pair.pos1.rows(), "flow has one row per frame-1 point");
      for (const auto& [name, values] : pair.labels) {
        check(static_cast<Eigen::Index>(values.size()) == pair.pos1.rows(), "a label has one value per frame-1 point");
      }
    });
  }
  // Out of range indices are FileErrors, not crashes.
  check(!attempt([&] { log->pair(log->num_pairs()); }), "pair(num_pairs()) throws");
  check(!attempt([&] { log->sweep(-1); }), "sweep(-1) throws");
}

}  // namespace sceneflow::fuzz
