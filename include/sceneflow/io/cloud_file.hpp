#pragma once
/// One entry point for single sweeps, dispatching on the file extension:
///   .bin      KITTI velodyne (x y z intensity)
///   .pcd.bin  nuScenes (x y z intensity ring)
///   .ply      PLY
///   .pcd      PCD
///   .npy      [N,3+] numeric array: xyz, further columns as fields "column_3", ...
///   .npz      a single cloud under "points" (with every other 1-D numeric [N]
///             array as a float field), or frame 1 of a pair file ("pos1" or "points1")

#include <string>
#include <vector>

#include "sceneflow/core/point_cloud.hpp"
#include "sceneflow/io/read_options.hpp"

namespace sceneflow::io {

/// The extensions read_cloud understands, e.g. ".pcd.bin".
const std::vector<std::string>& supported_cloud_extensions();

/// True when `path` ends in one of supported_cloud_extensions(), optionally followed by ".zst" (case-insensitive).
bool has_cloud_extension(const std::string& path);

/// Reads a sweep in any supported format. An unknown extension is a
/// core::FileError listing the supported ones.
core::PointCloud read_cloud(const std::string& path, const ReadOptions& o = {});

/// Writes a sweep in the format of the extension (.ply, .pcd binary; .npy as
/// float32 [N,3+F] with fields in name order; .npz under "points" plus each field).
void write_cloud(const std::string& path, const core::PointCloud& c);

}  // namespace sceneflow::io
