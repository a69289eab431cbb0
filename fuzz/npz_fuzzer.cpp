// Feeds arbitrary bytes to the .npz reader and, when they form an archive,
// to the pair-layout readers. core::FileError is expected; anything else is a bug.

#include <cstdint>

#include "sceneflow/core/error.hpp"
#include "sceneflow/io/npz.hpp"
#include "sceneflow/io/pair_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace io = sceneflow::io;
  io::NpzArchive archive;
  try {
    archive = io::parse_npz(data, size, "fuzz.npz");
  } catch (const sceneflow::core::FileError&) {
    return 0;
  }
  for (bool drop : {false, true}) {
    io::ReadOptions options;
    options.drop_non_finite = drop;
    try {
      io::pair_from_npz(archive, "fuzz.npz", options);
    } catch (const sceneflow::core::FileError&) {
    }
  }
  return 0;
}
