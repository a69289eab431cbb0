// Feeds arbitrary bytes to the Arrow IPC (Feather v2) file and stream reader,
// then reads every column through every accessor.
// core::FileError is expected for bad input; anything else is a bug.

#include <cstdint>
#include <string>

#include "sceneflow/core/error.hpp"
#include "sceneflow/io/feather.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace io = sceneflow::io;
  try {
    const io::FeatherTable table = io::parse_feather(data, size, "fuzz.feather");
    if (table.num_rows() < 0) __builtin_trap();
    try {
      if (table.has_column("x")) table.type("x");  // throws when "x" names several columns
    } catch (const sceneflow::core::FileError&) {
    }
    for (const std::string& column : table.column_names()) {
      try {
        table.type(column);
        table.null_count(column);
      } catch (const sceneflow::core::FileError&) {
      }
      try {
        table.numbers(column);
      } catch (const sceneflow::core::FileError&) {
      }
      try {
        table.floats(column);
      } catch (const sceneflow::core::FileError&) {
      }
      try {
        table.integers(column);
      } catch (const sceneflow::core::FileError&) {
      }
      try {
        table.strings(column);
      } catch (const sceneflow::core::FileError&) {
      }
    }
  } catch (const sceneflow::core::FileError&) {
  }
  return 0;
}
