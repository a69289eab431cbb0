#pragma once
/// The integer cell of a point on a grid of cubic voxels, and its hash: the voxel maps of the odometry, the voxel
/// downsampling of ICP, the clustering grid and the patch covering share them.

#include <cstdint>
#include <cstddef>
#include <tuple>

namespace sceneflow::core {

struct VoxelKey {
  std::int64_t x, y, z;
  bool operator==(const VoxelKey& o) const { return x == o.x && y == o.y && z == o.z; }
  bool operator<(const VoxelKey& o) const { return std::tie(x, y, z) < std::tie(o.x, o.y, o.z); }
};

struct VoxelHash {
  std::size_t operator()(const VoxelKey& k) const {
    // The spatial hash of Teschner et al. (2003), with KISS-ICP's constants.
    return static_cast<std::size_t>((k.x * 73856093) ^ (k.y * 19349669) ^ (k.z * 83492791));
  }
};

}  // namespace sceneflow::core
