// Feeds arbitrary bytes to the PLY parser (both non-finite policies), then
// writes what it read in both PLY formats and reads it back.
// core::FileError is expected for bad input; anything else is a bug.

#include <cstdint>
#include <cstdlib>

#include "sceneflow/core/error.hpp"
#include "sceneflow/io/ply.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace io = sceneflow::io;
  for (bool drop : {false, true}) {
    io::ReadOptions options;
    options.drop_non_finite = drop;
    sceneflow::core::PointCloud cloud;
    try {
      cloud = io::parse_ply(data, size, "fuzz.ply", options);
    } catch (const sceneflow::core::FileError&) {
      continue;
    }
    if (cloud.size() == 0) std::abort();  // readers never return an empty cloud
    for (auto format : {io::PlyFormat::kAscii, io::PlyFormat::kBinaryLittleEndian}) {
      std::vector<std::uint8_t> bytes;
      try {
        bytes = io::serialize_ply(cloud, format);
      } catch (const sceneflow::core::Error&) {
        continue;  // e.g. a property name the writer cannot express
      }
      io::ReadOptions keep_all;
      keep_all.drop_non_finite = true;
      try {
        const sceneflow::core::PointCloud back = io::parse_ply(bytes.data(), bytes.size(), "round-trip.ply", keep_all);
        if (back.size() != cloud.size()) std::abort();
      } catch (const sceneflow::core::FileError&) {
        std::abort();  // what the writer writes, the reader must read
      }
    }
  }
  return 0;
}
