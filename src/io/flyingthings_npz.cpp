#include "sceneflow/io/flyingthings_npz.hpp"

#include "pair_layout.hpp"

namespace sceneflow::io {

core::FramePair flyingthings_from_npz(const NpzArchive& archive, const std::string& path,
                                      const ReadOptions& options) {
  return detail::pair_from_archive(archive, path, options, detail::kFlyingThingsNames);
}

NpzArchive flyingthings_to_npz(const core::FramePair& pair, const std::string& path) {
  return detail::pair_to_archive(pair, path, detail::kFlyingThingsNames);
}

core::FramePair read_flyingthings(const std::string& path, const ReadOptions& options) {
  return flyingthings_from_npz(read_npz(path), path, options);
}

void write_flyingthings(const std::string& path, const core::FramePair& pair) {
  write_npz(path, flyingthings_to_npz(pair, path), true);
}

}  // namespace sceneflow::io
