// Feeds arbitrary bytes to the gate in front of LibTorch's archive reader (nn/torch_archive.hpp), which must
// answer every input with core::FileError or accept it. An accepted input must really be what the gate promises:
// every member in one top folder, nothing but code inflated, and the members' stored bytes within the file.

#include <cstdint>
#include <cstdlib>
#include <string>

#include "sceneflow/core/error.hpp"
#include "sceneflow/io/zip_reader.hpp"
#include "sceneflow/nn/torch_archive.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace sf = sceneflow;
  try {
    sf::nn::check_torch_archive(data, size, "fuzz.pt", "model file");
  } catch (const sf::core::FileError&) {
    return 0;
  }
  const sf::io::ZipReader zip(data, size, "fuzz.pt");
  const std::string& first = zip.entries().front().name;
  const std::string top = first.substr(0, first.find('/') + 1);
  std::uint64_t stored = 0;
  for (const sf::io::ZipEntry& e : zip.entries()) {
    if (e.name.compare(0, top.size(), top) != 0 || e.encrypted) std::abort();
    const bool code = e.name.find("/code/") != std::string::npos;
    if (!e.stored && !code) std::abort();
    stored += e.compressed_size;
  }
  if (stored > size) std::abort();
  return 0;
}
