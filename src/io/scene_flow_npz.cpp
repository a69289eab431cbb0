#include "sceneflow/io/scene_flow_npz.hpp"

#include "pair_layout.hpp"

namespace sceneflow::io {

core::FramePair kitti_sceneflow_from_npz(const NpzArchive& archive, const std::string& path,
                                         const ReadOptions& options) {
  return detail::pair_from_archive(archive, path, options, detail::kKittiNames);
}

NpzArchive kitti_sceneflow_to_npz(const core::FramePair& pair, const std::string& path) {
  return detail::pair_to_archive(pair, path, detail::kKittiNames);
}

core::FramePair read_kitti_sceneflow(const std::string& path, const ReadOptions& options) {
  return kitti_sceneflow_from_npz(read_npz(path), path, options);
}

void write_kitti_sceneflow(const std::string& path, const core::FramePair& pair) {
  write_npz(path, kitti_sceneflow_to_npz(pair, path), true);
}

}  // namespace sceneflow::io
