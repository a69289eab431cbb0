#pragma once
/// NumPy .npz archives (zip files of .npy members), stored or deflated, via libzip.

#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "sceneflow/io/npy.hpp"

namespace sceneflow::io {

/// Arrays by name; keys carry no ".npy" suffix (as numpy.load shows them).
using NpzArchive = std::map<std::string, NpyArray>;

/// Parses the bytes of a whole .npz file (stored and deflated members).
/// Throws core::FileError naming `name_for_errors` and, where it applies, the member.
NpzArchive parse_npz(const std::uint8_t* data, std::size_t size, const std::string& name_for_errors);

/// The bytes of a .npz file holding `arrays`, each as member "<key>.npy";
/// `compress` selects deflate (numpy.savez_compressed) or stored (numpy.savez).
std::vector<std::uint8_t> serialize_npz(const NpzArchive& arrays, bool compress = true);

/// Reads a .npz file; throws core::FileError (path + reason).
NpzArchive read_npz(const std::string& path);

/// Writes a .npz file atomically; throws core::FileError (path + reason).
void write_npz(const std::string& path, const NpzArchive& arrays, bool compress = true);

}  // namespace sceneflow::io
