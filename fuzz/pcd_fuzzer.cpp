// Feeds arbitrary bytes to the PCD parser (both non-finite policies), then
// writes what it read in both PCD formats and reads it back.
// core::FileError is expected for bad input; anything else is a bug.

#include <cstdint>
#include <cstdlib>

#include "sceneflow/core/error.hpp"
#include "sceneflow/io/pcd.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace io = sceneflow::io;
  for (bool drop : {false, true}) {
    io::ReadOptions options;
    options.drop_non_finite = drop;
    sceneflow::core::PointCloud cloud;
    try {
      cloud = io::parse_pcd(data, size, "fuzz.pcd", options);
    } catch (const sceneflow::core::FileError&) {
      continue;
    }
    if (cloud.size() == 0) std::abort();
    for (auto format : {io::PcdFormat::kAscii, io::PcdFormat::kBinary}) {
      std::vector<std::uint8_t> bytes;
      try {
        bytes = io::serialize_pcd(cloud, format);
      } catch (const sceneflow::core::Error&) {
        continue;  // e.g. a field name the writer cannot express
      }
      io::ReadOptions keep_all;
      keep_all.drop_non_finite = true;
      try {
        const sceneflow::core::PointCloud back = io::parse_pcd(bytes.data(), bytes.size(), "round-trip.pcd", keep_all);
        if (back.size() != cloud.size()) std::abort();
      } catch (const sceneflow::core::FileError&) {
        std::abort();
      }
    }
  }
  return 0;
}
