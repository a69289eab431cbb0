#include "sceneflow/io/zip_reader.hpp"

#include <zip.h>

#include "sceneflow/core/error.hpp"
#include "zip_support.hpp"

namespace sceneflow::io {

struct ZipReader::Archive {
  detail::ArchivePtr zip;
};

ZipReader::ZipReader(const std::uint8_t* data, std::size_t size, std::string name_for_errors)
    : archive_(std::make_unique<Archive>()), name_(std::move(name_for_errors)) {
  if (size == 0) throw core::FileError(name_, "empty file (0 bytes), not a zip archive");
  detail::ZipError error;
  detail::SourcePtr source(zip_source_buffer_create(data, size, 0, &error.error));
  if (!source) throw core::FileError(name_, "cannot read archive: " + error.text());
  archive_->zip.reset(zip_open_from_source(source.get(), ZIP_RDONLY | ZIP_CHECKCONS, &error.error));
  if (!archive_->zip) throw core::FileError(name_, "not a valid zip archive: " + error.text());
  source.release();  // now owned by the archive

  const zip_int64_t count = zip_get_num_entries(archive_->zip.get(), 0);
  for (zip_int64_t i = 0; i < count; ++i) {
    zip_stat_t stat;
    zip_stat_init(&stat);
    if (zip_stat_index(archive_->zip.get(), static_cast<zip_uint64_t>(i), 0, &stat) != 0 ||
        !(stat.valid & ZIP_STAT_NAME) || !(stat.valid & ZIP_STAT_SIZE) || !(stat.valid & ZIP_STAT_COMP_SIZE) ||
        !(stat.valid & ZIP_STAT_COMP_METHOD)) {
      throw core::FileError(name_, "cannot read entry " + std::to_string(i) + " of the zip directory");
    }
    ZipEntry e;
    e.name = stat.name;
    e.size = stat.size;
    e.compressed_size = stat.comp_size;
    e.stored = stat.comp_method == ZIP_CM_STORE;
    e.encrypted = (stat.valid & ZIP_STAT_ENCRYPTION_METHOD) && stat.encryption_method != ZIP_EM_NONE;
    entries_.push_back(std::move(e));
  }
}

ZipReader::~ZipReader() = default;

std::vector<std::uint8_t> ZipReader::read(std::size_t index, std::size_t max_size) const {
  if (index >= entries_.size()) throw core::FileError(name_, "no zip entry " + std::to_string(index));
  const ZipEntry& e = entries_[index];
  if (e.encrypted) throw core::FileError(name_, "member '" + e.name + "' is encrypted");
  const std::uint64_t most = e.stored ? e.compressed_size : e.compressed_size * detail::kMaxDeflateRatio + 1024;
  if (e.size > most || e.size > max_size) {
    throw core::FileError(name_, "member '" + e.name + "' claims " + std::to_string(e.size) + " bytes (at most " +
                                     std::to_string(max_size) + " expected)");
  }
  detail::MemberPtr file(zip_fopen_index(archive_->zip.get(), index, 0));
  if (!file) throw core::FileError(name_, "cannot open member '" + e.name + "': " + zip_strerror(archive_->zip.get()));
  std::vector<std::uint8_t> bytes(static_cast<std::size_t>(e.size));
  std::size_t done = 0;
  // Reading on to EOF (one byte past the recorded size) makes libzip verify the CRC.
  std::uint8_t extra = 0;
  for (;;) {
    std::uint8_t* out = done < bytes.size() ? bytes.data() + done : &extra;
    const std::size_t want = done < bytes.size() ? bytes.size() - done : 1;
    const zip_int64_t got = zip_fread(file.get(), out, want);
    if (got < 0) throw core::FileError(name_, "cannot read member '" + e.name + "': " + zip_file_strerror(file.get()));
    if (got == 0) break;
    if (done >= bytes.size()) throw core::FileError(name_, "member '" + e.name + "' is longer than its recorded size");
    done += static_cast<std::size_t>(got);
  }
  if (done != bytes.size()) throw core::FileError(name_, "member '" + e.name + "' is shorter than its recorded size");
  return bytes;
}

}  // namespace sceneflow::io
