#pragma once
/// A folder of sweeps read as a time sequence.

#include <cstdint>
#include <string>
#include <vector>

#include "sceneflow/core/point_cloud.hpp"
#include "sceneflow/io/read_options.hpp"

namespace sceneflow::io {

/// Every regular file in `directory` with a supported cloud extension
/// (cloud_file.hpp), sorted by file name; sweeps are read on demand.
class SweepSequence {
 public:
  /// Throws core::FileError when the folder is missing, not a folder, or holds no sweep.
  explicit SweepSequence(std::string directory, ReadOptions options = {});

  /// Number of sweeps.
  std::int64_t size() const;
  /// Full paths of the sweeps, in order.
  const std::vector<std::string>& paths() const;
  /// Reads sweep i (0 <= i < size()).
  core::PointCloud sweep(std::int64_t i) const;
  /// Number of pairs (t, t+stride); stride >= 1.
  std::int64_t num_pairs(std::int64_t stride = 1) const;
  /// Pair i: sweep i as pos1 and sweep i+stride as pos2, unlabeled (flow empty).
  core::FramePair pair(std::int64_t i, std::int64_t stride = 1) const;

 private:
  std::string directory_;
  ReadOptions options_;
  std::vector<std::string> paths_;
};

}  // namespace sceneflow::io
