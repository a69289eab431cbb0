// Feeds arbitrary bytes to the .npy parser. core::FileError is the expected
// outcome for bad input; any other exception, crash or sanitizer report is a bug.
// A parsed array must also survive serialize -> parse unchanged.

#include <cstdint>
#include <cstdlib>

#include "sceneflow/core/error.hpp"
#include "sceneflow/io/npy.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace io = sceneflow::io;
  io::NpyArray array;
  try {
    array = io::parse_npy(data, size, "fuzz.npy");
  } catch (const sceneflow::core::FileError&) {
    return 0;
  }
  const std::vector<float> values = array.to_float32();
  if (static_cast<std::int64_t>(values.size()) != array.numel()) std::abort();
  if (!io::is_floating(array.dtype) && array.to_int64().size() != values.size()) std::abort();
  const std::vector<std::uint8_t> bytes = io::serialize_npy(array);
  const io::NpyArray back = io::parse_npy(bytes.data(), bytes.size(), "round-trip.npy");
  if (back.dtype != array.dtype || back.shape != array.shape || back.bytes != array.bytes) std::abort();
  return 0;
}
