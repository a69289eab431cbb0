#pragma once
/// Raw LiDAR sweeps: KITTI velodyne .bin (float32 x y z intensity per point)
/// and nuScenes .pcd.bin (float32 x y z intensity ring per point).

#include <cstddef>
#include <cstdint>
#include <string>

#include "sceneflow/core/point_cloud.hpp"
#include "sceneflow/io/read_options.hpp"

namespace sceneflow::io {

/// Reads a KITTI .bin sweep: xyz plus fields["intensity"].
core::PointCloud read_kitti_bin(const std::string& path, const ReadOptions& o = {});
/// Writes a KITTI .bin sweep: fields["intensity"] or 0 when absent.
void write_kitti_bin(const std::string& path, const core::PointCloud& c);

/// Reads a nuScenes .pcd.bin sweep: xyz plus fields["intensity"], fields["ring"].
core::PointCloud read_nuscenes_bin(const std::string& path, const ReadOptions& o = {});
/// Writes a nuScenes .pcd.bin sweep: fields "intensity" and "ring" (0 when absent).
void write_nuscenes_bin(const std::string& path, const core::PointCloud& c);

/// Parses the bytes of a KITTI .bin sweep; `name` names it in errors.
core::PointCloud parse_kitti_bin(const std::uint8_t* data, std::size_t size, const std::string& name,
                                 const ReadOptions& o = {});
/// Parses the bytes of a nuScenes .pcd.bin sweep.
core::PointCloud parse_nuscenes_bin(const std::uint8_t* data, std::size_t size, const std::string& name,
                                    const ReadOptions& o = {});

}  // namespace sceneflow::io
