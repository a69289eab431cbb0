#include "sceneflow/io/pair_file.hpp"

#include "sceneflow/core/error.hpp"
#include "sceneflow/io/av2_flow_export.hpp"
#include "sceneflow/io/flyingthings_npz.hpp"
#include "sceneflow/io/scene_flow_npz.hpp"

namespace sceneflow::io {

core::FramePair pair_from_npz(const NpzArchive& archive, const std::string& path, const ReadOptions& o) {
  // Frame 1 decides first, so that a file missing only its second frame is
  // reported as such rather than as an unknown layout.
  if (archive.count("pos1") > 0) return kitti_sceneflow_from_npz(archive, path, o);
  if (is_av2_flow_export(archive)) return av2_flow_export_from_npz(archive, path, o);
  if (archive.count("points1") > 0) return flyingthings_from_npz(archive, path, o);
  if (archive.count("pos2") > 0) return kitti_sceneflow_from_npz(archive, path, o);
  if (archive.count("points2") > 0) return flyingthings_from_npz(archive, path, o);
  std::string names;
  for (const auto& entry : archive) names += (names.empty() ? "" : ", ") + entry.first;
  throw core::FileError(path, "not a pair file: neither 'pos1'/'pos2' (KITTI layout) nor 'points1'/'points2' "
                              "(FlyingThings layout) nor 'pc1'/'pc2' (Argoverse 2 export) found (arrays in file: " +
                                  (names.empty() ? std::string("none") : names) + ")");
}

core::FramePair read_pair(const std::string& path, const ReadOptions& o) { return pair_from_npz(read_npz(path), path, o); }

}  // namespace sceneflow::io
