#include "sceneflow/io/npz.hpp"

#include <zip.h>

#include <algorithm>
#include <limits>
#include <memory>

#include "file_buffer.hpp"
#include "npy_header.hpp"
#include "sceneflow/core/error.hpp"
#include "sceneflow/io/atomic_file.hpp"
#include "zip_support.hpp"

namespace sceneflow::io {

namespace {

using detail::ArchivePtr;
using detail::MemberPtr;
using detail::SourcePtr;
using detail::ZipError;

using detail::kMaxDeflateRatio;

/// Reads exactly n bytes of a member; false when it ends early.
bool read_exact(zip_file_t* file, std::uint8_t* out, std::size_t n, const std::string& path,
                const std::string& member) {
  std::size_t done = 0;
  while (done < n) {
    const zip_int64_t got = zip_fread(file, out + done, n - done);
    if (got < 0) throw core::FileError(path, "cannot read member '" + member + "': " + zip_file_strerror(file));
    if (got == 0) return false;
    done += static_cast<std::size_t>(got);
  }
  return true;
}

/// Reads one member as a .npy array, inflating its data straight into the
/// array's storage.
NpyArray read_member(zip_t* archive, zip_uint64_t index, const zip_stat_t& stat, const std::string& path,
                     const std::string& member) {
  if ((stat.valid & ZIP_STAT_ENCRYPTION_METHOD) && stat.encryption_method != ZIP_EM_NONE) {
    throw core::FileError(path, "member '" + member + "' is encrypted");
  }
  if (!(stat.valid & ZIP_STAT_SIZE) || !(stat.valid & ZIP_STAT_COMP_SIZE)) {
    throw core::FileError(path, "member '" + member + "' has no recorded size");
  }
  // A corrupt directory may claim any size; never allocate more than the
  // compressed bytes can inflate to.
  const zip_uint64_t bound =
      stat.comp_size > (zip_uint64_t{1} << 40) ? stat.comp_size : stat.comp_size * kMaxDeflateRatio + 1024;
  if (stat.size > bound || stat.size > std::numeric_limits<std::size_t>::max() / 2) {
    throw core::FileError(path, "member '" + member + "' claims " + std::to_string(stat.size) + " bytes from " +
                                    std::to_string(stat.comp_size) + " compressed bytes: corrupt archive");
  }
  const auto size = static_cast<std::size_t>(stat.size);
  MemberPtr file(zip_fopen_index(archive, index, 0));
  if (!file) throw core::FileError(path, "cannot open member '" + member + "': " + zip_strerror(archive));
  auto truncated = [&]() {
    return core::FileError(path, "member '" + member + "' is shorter than its recorded size");
  };

  NpyArray array;
  try {
    std::vector<std::uint8_t> header(std::min(size, detail::kNpyPreambleSize));
    if (!read_exact(file.get(), header.data(), header.size(), path, member)) throw truncated();
    const std::size_t header_size = detail::npy_header_size(header.data(), header.size(), size, member);
    const std::size_t preamble = header.size();
    header.resize(header_size);
    if (!read_exact(file.get(), header.data() + preamble, header_size - preamble, path, member)) throw truncated();
    detail::NpyHeader parsed = detail::parse_npy_header(header.data(), header_size, size, member);
    array.dtype = parsed.dtype;
    array.shape = std::move(parsed.shape);
    array.bytes.resize(parsed.data_size);
    if (!read_exact(file.get(), array.bytes.data(), parsed.data_size, path, member)) throw truncated();
    if (parsed.fortran_order) detail::fortran_to_c_order(array);
  } catch (const core::FileError& e) {
    if (e.path() == path) throw;
    throw core::FileError(path, "member '" + member + "': " + e.reason());
  }
  // Reading on to EOF makes libzip verify the CRC.
  std::uint8_t extra[16];
  const zip_int64_t more = zip_fread(file.get(), extra, sizeof extra);
  if (more < 0) {
    throw core::FileError(path, "cannot read member '" + member + "': " + zip_file_strerror(file.get()));
  }
  if (more > 0) throw core::FileError(path, "member '" + member + "' is longer than its recorded size");
  return array;
}

}  // namespace

NpzArchive parse_npz(const std::uint8_t* data, std::size_t size, const std::string& path) {
  if (size == 0) throw core::FileError(path, "empty file (0 bytes), not a .npz archive");
  ZipError error;
  SourcePtr source(zip_source_buffer_create(data, size, 0, &error.error));
  if (!source) throw core::FileError(path, "cannot read archive: " + error.text());
  ArchivePtr archive(zip_open_from_source(source.get(), ZIP_RDONLY | ZIP_CHECKCONS, &error.error));
  if (!archive) throw core::FileError(path, "not a valid .npz (zip) archive: " + error.text());
  source.release();  // now owned by the archive

  NpzArchive arrays;
  const zip_int64_t count = zip_get_num_entries(archive.get(), 0);
  for (zip_int64_t i = 0; i < count; ++i) {
    const auto index = static_cast<zip_uint64_t>(i);
    zip_stat_t stat;
    zip_stat_init(&stat);
    if (zip_stat_index(archive.get(), index, 0, &stat) != 0 || !(stat.valid & ZIP_STAT_NAME)) {
      throw core::FileError(path, "cannot read entry " + std::to_string(i) + ": " + zip_strerror(archive.get()));
    }
    const std::string member = stat.name;
    if (!member.empty() && member.back() == '/') continue;  // a folder entry holds no data
    std::string key = member;
    if (key.size() > 4 && key.compare(key.size() - 4, 4, ".npy") == 0) key.resize(key.size() - 4);
    if (arrays.count(key) > 0) throw core::FileError(path, "array '" + key + "' appears twice");
    arrays.emplace(key, read_member(archive.get(), index, stat, path, member));
  }
  return arrays;
}

std::vector<std::uint8_t> serialize_npz(const NpzArchive& arrays, bool compress) {
  if (arrays.empty()) {
    // libzip writes nothing for an empty archive; NumPy writes the bare
    // end-of-central-directory record.
    std::vector<std::uint8_t> eocd(22, 0);
    eocd[0] = 'P', eocd[1] = 'K', eocd[2] = 5, eocd[3] = 6;
    return eocd;
  }
  std::vector<std::vector<std::uint8_t>> members;  // must outlive zip_close
  members.reserve(arrays.size());
  for (const auto& [key, array] : arrays) members.push_back(serialize_npy(array));

  ZipError error;
  SourcePtr buffer(zip_source_buffer_create(nullptr, 0, 0, &error.error));
  if (!buffer) throw core::Error("cannot create an in-memory archive: " + error.text());
  ArchivePtr archive(zip_open_from_source(buffer.get(), ZIP_TRUNCATE, &error.error));
  if (!archive) throw core::Error("cannot create an in-memory archive: " + error.text());
  zip_source_keep(buffer.get());  // the archive now holds one reference; keep ours for reading back

  std::size_t m = 0;
  for (const auto& [key, array] : arrays) {
    const std::vector<std::uint8_t>& bytes = members[m++];
    zip_source_t* member = zip_source_buffer(archive.get(), bytes.data(), bytes.size(), 0);
    if (!member) throw core::Error("cannot add array '" + key + "': " + zip_strerror(archive.get()));
    const zip_int64_t index = zip_file_add(archive.get(), (key + ".npy").c_str(), member, ZIP_FL_ENC_UTF_8);
    if (index < 0) {
      zip_source_free(member);
      throw core::Error("cannot add array '" + key + "': " + zip_strerror(archive.get()));
    }
    const auto uindex = static_cast<zip_uint64_t>(index);
    // A fixed timestamp makes equal inputs give byte-identical files.
    if (zip_set_file_compression(archive.get(), uindex, compress ? ZIP_CM_DEFLATE : ZIP_CM_STORE, 0) != 0 ||
        zip_file_set_mtime(archive.get(), uindex, 1577836800, 0) != 0) {
      throw core::Error("cannot add array '" + key + "': " + zip_strerror(archive.get()));
    }
  }
  if (zip_close(archive.get()) != 0) throw core::Error(std::string("cannot write archive: ") + zip_strerror(archive.get()));
  archive.release();

  std::vector<std::uint8_t> out;
  zip_stat_t stat;
  zip_stat_init(&stat);
  if (zip_source_stat(buffer.get(), &stat) == 0 && (stat.valid & ZIP_STAT_SIZE)) out.reserve(stat.size);
  if (zip_source_open(buffer.get()) != 0) {
    throw core::Error(std::string("cannot read the written archive: ") +
                      zip_error_strerror(zip_source_error(buffer.get())));
  }
  std::uint8_t block[1 << 16];
  for (;;) {
    const zip_int64_t got = zip_source_read(buffer.get(), block, sizeof block);
    if (got < 0) {
      zip_source_close(buffer.get());
      throw core::Error(std::string("cannot read the written archive: ") +
                        zip_error_strerror(zip_source_error(buffer.get())));
    }
    if (got == 0) break;
    out.insert(out.end(), block, block + got);
  }
  zip_source_close(buffer.get());
  return out;
}

NpzArchive read_npz(const std::string& path) {
  const detail::FileBuffer bytes = detail::read_file_buffer(path);
  return parse_npz(bytes.data.get(), bytes.size, path);
}

void write_npz(const std::string& path, const NpzArchive& arrays, bool compress) {
  std::vector<std::uint8_t> bytes;
  try {
    bytes = serialize_npz(arrays, compress);
  } catch (const core::FileError&) {
    throw;
  } catch (const core::Error& e) {
    throw core::FileError(path, e.what());
  }
  write_file_atomically(path, bytes);
}

}  // namespace sceneflow::io
