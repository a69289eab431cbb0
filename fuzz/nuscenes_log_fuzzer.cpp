// nuScenes logs with one part replaced by arbitrary bytes: a mode byte, then the bytes of one of the six JSON
// tables (mode & 7 = 0..5, in the order of kNuscenesTables) or of sweep k0 / s1 (.pcd.bin, mode & 7 = 6 / 7) of
// the tiny dataroot in nuscenes_fixture.hpp; every other file stays valid.
// Bits 3-4: the scene read (scene-0001, none named, scene-0002, or scene-0001 with the table folder itself as the
// log); bit 5: drop_non_finite.

#include <array>
#include <cstdint>
#include <string>

#include "log_fuzz_support.hpp"
#include "nuscenes_fixture.hpp"

namespace {

namespace io = sceneflow::io;
namespace fz = sceneflow::fuzz;

// A valid .pcd.bin sweep (x y z intensity ring float32 per point), 3 points, different per index.
std::string sweep_bytes(int index) {
  std::array<float, 15> values{};
  for (int p = 0; p < 3; ++p) {
    values[static_cast<std::size_t>(5 * p + 0)] = 2.0f + static_cast<float>(p * index);
    values[static_cast<std::size_t>(5 * p + 1)] = 0.5f * static_cast<float>(p);
    values[static_cast<std::size_t>(5 * p + 2)] = -1.0f + 0.25f * static_cast<float>(index);
    values[static_cast<std::size_t>(5 * p + 3)] = 10.0f * static_cast<float>(p);
    values[static_cast<std::size_t>(5 * p + 4)] = static_cast<float>(p);
  }
  return std::string(reinterpret_cast<const char*>(values.data()), sizeof values);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const unsigned mode = data[0];
  const unsigned which = mode & 7u;
  const unsigned scene = (mode >> 3) & 3u;
  io::ReadOptions options;
  options.drop_non_finite = (mode & 32u) != 0;
  const std::string_view bytes(reinterpret_cast<const char*>(data) + 1, size - 1);

  const fz::fs::path root = fz::fresh_scratch_dir() / "nuscenes";
  const fz::fs::path tables = root / "v1.0-mini";
  for (std::size_t i = 0; i < fz::kNuscenesTables.size(); ++i) {
    fz::put_file(tables / std::string(fz::kNuscenesTables[i].name), which == i ? bytes : fz::kNuscenesTables[i].json);
  }
  for (std::size_t i = 0; i < fz::kNuscenesSweeps.size(); ++i) {
    const std::string path = (root / std::string(fz::kNuscenesSweeps[i])).string();
    fz::put_file(path, which == 6 + i ? std::string(bytes) : sweep_bytes(static_cast<int>(i)));
  }
  fz::attempt([&] { (void)io::nuscenes_scenes(root.string()); });
  const std::string name = scene == 1 ? "" : scene == 2 ? "scene-0002" : "scene-0001";
  fz::read_whole_log((scene == 3 ? tables : root).string(), io::LogFormat::kNuscenes, options, name);
  return 0;
}
