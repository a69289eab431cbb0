#pragma once
/// The integer cell of a point on a grid of cubic voxels, and its hash: the voxel maps of the odometry, the voxel
/// downsampling of ICP, the clustering grid and the patch covering share them.

#include <cmath>
#include <cstdint>
#include <cstddef>
#include <tuple>

namespace sceneflow::core {

struct VoxelKey {
  std::int64_t x, y, z;
  bool operator==(const VoxelKey& o) const { return x == o.x && y == o.y && z == o.z; }
  bool operator<(const VoxelKey& o) const { return std::tie(x, y, z) < std::tie(o.x, o.y, o.z); }
};

/// The voxel of side `size` holding the point (x, y, z).
inline VoxelKey voxel_of(double x, double y, double z, double size) {
  return {static_cast<std::int64_t>(std::floor(x / size)), static_cast<std::int64_t>(std::floor(y / size)),
          static_cast<std::int64_t>(std::floor(z / size))};
}

struct VoxelHash {
  std::size_t operator()(const VoxelKey& k) const {
    // The spatial hash of Teschner et al. (2003), with KISS-ICP's constants.
    return static_cast<std::size_t>((k.x * 73856093) ^ (k.y * 19349669) ^ (k.z * 83492791));
  }
};

}  // namespace sceneflow::core
