// Argoverse 2 logs with one file replaced by arbitrary bytes: a mode byte, then the bytes of the replaced file
// in a copy of the fixture log tests/io/data/av2-log (embedded at build time by embed_files.cmake into
// av2_fixture.inc, so the target needs no path at run time).
// mode % 5: 0 city_SE3_egovehicle.feather, 1 annotations.feather, 2 / 3 sweep 1000000000 / 1100000000.feather,
// 4 a third sweep 1200000000.feather (no pose, no cuboids); (mode / 5) % 2: drop_non_finite;
// (mode / 10) % 3: 1 leaves annotations.feather out, 2 city_SE3_egovehicle.feather (unless it is the one replaced).

#include <cstddef>
#include <cstdint>
#include <string>

#include "log_fuzz_support.hpp"

namespace {

struct EmbeddedFile {
  const char* path;
  const unsigned char* bytes;
  std::size_t size;
};

#include "av2_fixture.inc"

namespace io = sceneflow::io;
namespace fz = sceneflow::fuzz;

constexpr const char* kReplaced[] = {"city_SE3_egovehicle.feather", "annotations.feather",
                                     "sensors/lidar/1000000000.feather", "sensors/lidar/1100000000.feather",
                                     "sensors/lidar/1200000000.feather"};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const unsigned mode = data[0];
  const std::string replaced = kReplaced[mode % 5];
  io::ReadOptions options;
  options.drop_non_finite = (mode / 5) % 2 != 0;
  const unsigned leave_out = (mode / 10) % 3;

  const fz::fs::path log = fz::fresh_scratch_dir() / "log";
  for (const EmbeddedFile& file : kEmbeddedFiles) {
    const std::string path = file.path;
    if (path == replaced) continue;
    if ((leave_out == 1 && path == "annotations.feather") || (leave_out == 2 && path == "city_SE3_egovehicle.feather")) continue;
    fz::put_file(log / path, file.bytes, file.size);
  }
  fz::put_file(log / replaced, data + 1, size - 1);
  fz::read_whole_log(log.string(), io::LogFormat::kAv2, options);
  return 0;
}
