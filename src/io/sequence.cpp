#include "sceneflow/io/sequence.hpp"

#include <algorithm>
#include <filesystem>
#include <system_error>

#include "sceneflow/core/error.hpp"
#include "sceneflow/io/cloud_file.hpp"

namespace sceneflow::io {

namespace fs = std::filesystem;

SweepSequence::SweepSequence(std::string directory, ReadOptions options)
    : directory_(std::move(directory)), options_(options) {
  std::error_code ec;
  const auto status = fs::status(directory_, ec);
  if (status.type() == fs::file_type::not_found) throw core::FileError(directory_, "no such folder");
  if (status.type() != fs::file_type::directory) throw core::FileError(directory_, "is not a folder");
  std::vector<std::pair<std::string, std::string>> found;  // (file name, full path)
  fs::directory_iterator it(directory_, ec);
  if (ec) throw core::FileError(directory_, "cannot list the folder: " + ec.message());
  for (; it != fs::directory_iterator(); it.increment(ec)) {
    if (ec) throw core::FileError(directory_, "cannot list the folder: " + ec.message());
    const fs::path& path = it->path();
    std::error_code file_ec;
    if (!fs::is_regular_file(it->status(file_ec)) || !has_cloud_extension(path.filename().string())) continue;
    found.emplace_back(path.filename().string(), path.string());
  }
  if (found.empty()) {
    std::string list;
    for (const std::string& ext : supported_cloud_extensions()) list += (list.empty() ? "" : ", ") + ext;
    throw core::FileError(directory_, "holds no sweep file (supported extensions: " + list + ")");
  }
  std::sort(found.begin(), found.end());
  paths_.reserve(found.size());
  for (auto& entry : found) paths_.push_back(std::move(entry.second));
}

std::int64_t SweepSequence::size() const { return static_cast<std::int64_t>(paths_.size()); }

const std::vector<std::string>& SweepSequence::paths() const { return paths_; }

core::PointCloud SweepSequence::sweep(std::int64_t i) const {
  if (i < 0 || i >= size()) {
    throw core::FileError(directory_, "sweep index " + std::to_string(i) + " is out of range (the folder holds " +
                                          std::to_string(size()) + " sweeps)");
  }
  return read_cloud(paths_[static_cast<std::size_t>(i)], options_);
}

std::int64_t SweepSequence::num_pairs(std::int64_t stride) const {
  if (stride < 1) throw core::Error("SweepSequence: stride must be >= 1, got " + std::to_string(stride));
  return std::max<std::int64_t>(0, size() - stride);
}

core::FramePair SweepSequence::pair(std::int64_t i, std::int64_t stride) const {
  const std::int64_t pairs = num_pairs(stride);
  if (i < 0 || i >= pairs) {
    throw core::FileError(directory_, "pair index " + std::to_string(i) + " with stride " + std::to_string(stride) +
                                          " is out of range (" + std::to_string(pairs) + " pairs)");
  }
  core::FramePair pair;
  pair.pos1 = sweep(i).xyz;
  pair.pos2 = sweep(i + stride).xyz;
  return pair;
}

}  // namespace sceneflow::io
