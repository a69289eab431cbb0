#pragma once
/// A gate in front of LibTorch's archive reader. Model files and checkpoints are LibTorch archives (zip files of
/// pickles, tensor storages and TorchScript class declarations), and LibTorch trusts what an archive records: it
/// allocates the sizes in the zip directory and compiles the TorchScript code it finds. A file from a stranger is
/// therefore checked here first, from the zip directory alone (libzip), before any byte of it reaches LibTorch.

#include <cstddef>
#include <cstdint>
#include <string>

namespace sceneflow::nn {

struct TorchArchiveLimits {
  std::size_t max_entries = 65536;          ///< a FlowNet3D archive has a few hundred
  std::size_t max_pickle_bytes = 64 << 20;  ///< data.pkl, constants.pkl
  std::size_t max_code_bytes = 4 << 20;     ///< each TorchScript file
};

/// Throws core::FileError naming `path` (`what` names the kind of file in the message, e.g. "model file") unless
/// `data` is an archive as torch::serialize::OutputArchive writes it: a consistent zip whose members lie in one top
/// folder, with a data.pkl and a version record, tensor storages under data/ and pickles kept uncompressed (so none
/// can claim more bytes than the file has), TorchScript text (the only members LibTorch deflates) within
/// `limits.max_code_bytes`, and that text only declaring classes (no `def`: no code that anything could run).
/// Sizes are checked before anything is read.
void check_torch_archive(const std::uint8_t* data, std::size_t size, const std::string& path, const std::string& what,
                         const TorchArchiveLimits& limits = {});

}  // namespace sceneflow::nn
