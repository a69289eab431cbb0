#include "sceneflow/io/zip_reader.hpp"

#include <gtest/gtest.h>

#include "io_test_support.hpp"

namespace sceneflow::io {
namespace {

using testing::ZipMember;

// The hand-written encoder of io_test_support is the independent writer.
std::vector<std::uint8_t> two_members() {
  return testing::zip_bytes({ZipMember{"top/a", testing::to_bytes("hello, zip"), false, false},
                             ZipMember{"top/b", std::vector<std::uint8_t>(4000, 7), true, false}});
}

TEST(ZipReader, ListsTheDirectoryAsTheWriterRecordedIt) {
  const std::vector<std::uint8_t> zip = two_members();
  const ZipReader reader(zip.data(), zip.size(), "z.zip");
  ASSERT_EQ(reader.entries().size(), 2u);
  EXPECT_EQ(reader.entries()[0].name, "top/a");
  EXPECT_EQ(reader.entries()[0].size, 10u);
  EXPECT_EQ(reader.entries()[0].compressed_size, 10u);
  EXPECT_TRUE(reader.entries()[0].stored);
  EXPECT_EQ(reader.entries()[1].name, "top/b");
  EXPECT_EQ(reader.entries()[1].size, 4000u);
  EXPECT_LT(reader.entries()[1].compressed_size, 100u);  // 4,000 equal bytes deflate to a few dozen
  EXPECT_FALSE(reader.entries()[1].stored);
  EXPECT_FALSE(reader.entries()[1].encrypted);
}

TEST(ZipReader, ReadsAStoredMemberExactly) {
  const std::vector<std::uint8_t> zip = two_members();
  const ZipReader reader(zip.data(), zip.size(), "z.zip");
  EXPECT_EQ(reader.read(0, 100), testing::to_bytes("hello, zip"));
}

TEST(ZipReader, InflatesADeflatedMember) {
  const std::vector<std::uint8_t> zip = two_members();
  const ZipReader reader(zip.data(), zip.size(), "z.zip");
  EXPECT_EQ(reader.read(1, 4000), std::vector<std::uint8_t>(4000, 7));
}

TEST(ZipReader, RefusesOversizedClaimsBeforeReading) {
  const std::vector<std::uint8_t> zip = two_members();
  const ZipReader reader(zip.data(), zip.size(), "z.zip");
  EXPECT_FILE_ERROR(reader.read(1, 3999), "z.zip", "member 'top/b' claims 4000 bytes (at most 3999 expected)");
  EXPECT_FILE_ERROR(reader.read(0, 9), "z.zip", "member 'top/a' claims 10 bytes (at most 9 expected)");
  EXPECT_FILE_ERROR(reader.read(2, 100), "z.zip", "no zip entry 2");
}

TEST(ZipReader, DetectsACorruptStoredMemberByItsCrc) {
  std::vector<std::uint8_t> zip = two_members();
  zip[30 + 5 + 3] ^= 0x20;  // a data byte of "top/a" (30-byte local header, 5-byte name)
  const ZipReader reader(zip.data(), zip.size(), "z.zip");
  EXPECT_FILE_ERROR(reader.read(0, 100), "z.zip", "cannot read member 'top/a'");
}

TEST(ZipReader, TruncatedEmptyOrForeignBytesAreFileErrors) {
  const std::vector<std::uint8_t> zip = two_members();
  for (const std::size_t keep : {zip.size() - 1, zip.size() / 2, std::size_t{4}}) {
    const std::vector<std::uint8_t> cut(zip.begin(), zip.begin() + static_cast<std::ptrdiff_t>(keep));
    SCOPED_TRACE(keep);
    EXPECT_FILE_ERROR(ZipReader(cut.data(), cut.size(), "cut.zip"), "cut.zip", "not a valid zip archive");
  }
  EXPECT_FILE_ERROR(ZipReader(zip.data(), 0, "e.zip"), "e.zip", "empty file");
  const std::vector<std::uint8_t> text = testing::to_bytes("just some text, no archive at all");
  EXPECT_FILE_ERROR(ZipReader(text.data(), text.size(), "t.zip"), "t.zip", "not a valid zip archive");
}

}  // namespace
}  // namespace sceneflow::io
