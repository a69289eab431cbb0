#pragma once
// The .npy header on its own, so that the .npz reader can inflate a member's
// data straight into the array instead of through an intermediate buffer.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "sceneflow/io/npy.hpp"

namespace sceneflow::io::detail {

/// Bytes needed to know the header size (magic, version, length field).
inline constexpr std::size_t kNpyPreambleSize = 12;

struct NpyHeader {
  DType dtype = DType::kFloat32;
  std::vector<std::int64_t> shape;
  bool fortran_order = false;
  std::size_t header_size = 0;  ///< magic + version + length + header text
  std::size_t data_size = 0;    ///< numel * item size
};

/// The total header size, from the first min(kNpyPreambleSize, file_size)
/// bytes of a .npy file of `file_size` bytes. Throws core::FileError.
std::size_t npy_header_size(const std::uint8_t* data, std::size_t available, std::size_t file_size,
                            const std::string& name);

/// Parses the header (the first header_size bytes) and checks that the
/// file's `file_size` bytes hold exactly the data it describes.
NpyHeader parse_npy_header(const std::uint8_t* data, std::size_t header_size, std::size_t file_size,
                           const std::string& name);

/// Reorders a Fortran-order array (as read from disk) into C order, in place.
void fortran_to_c_order(NpyArray& array);

}  // namespace sceneflow::io::detail
