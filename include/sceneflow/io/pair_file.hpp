#pragma once
/// Pair files in either .npz layout, detected from the array names.

#include <string>

#include "sceneflow/core/point_cloud.hpp"
#include "sceneflow/io/npz.hpp"
#include "sceneflow/io/read_options.hpp"

namespace sceneflow::io {

/// Reads a labeled or unlabeled pair: the KITTI layout when the file has
/// pos1/pos2, the FlyingThings layout when it has points1/points2, the Argoverse 2 export of ZeroFlow / ICP-Flow
/// when it has pc1/pc2 (av2_flow_export.hpp).
core::FramePair read_pair(const std::string& path, const ReadOptions& o = {});

/// As read_pair, for an already-parsed archive.
core::FramePair pair_from_npz(const NpzArchive& archive, const std::string& path, const ReadOptions& o = {});

}  // namespace sceneflow::io
