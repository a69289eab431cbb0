// Feeds arbitrary bytes to the KITTI .bin and nuScenes .pcd.bin parsers.
// core::FileError is expected for bad input; anything else is a bug.

#include <cstdint>

#include "sceneflow/core/error.hpp"
#include "sceneflow/io/raw_sweeps.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace io = sceneflow::io;
  for (bool drop : {false, true}) {
    io::ReadOptions options;
    options.drop_non_finite = drop;
    try {
      io::parse_kitti_bin(data, size, "fuzz.bin", options);
    } catch (const sceneflow::core::FileError&) {
    }
    try {
      io::parse_nuscenes_bin(data, size, "fuzz.pcd.bin", options);
    } catch (const sceneflow::core::FileError&) {
    }
  }
  return 0;
}
