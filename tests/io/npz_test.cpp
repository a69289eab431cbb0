#include "sceneflow/io/npz.hpp"

#include <gtest/gtest.h>

#include "io_test_support.hpp"

namespace sceneflow::io {
namespace {

using testing::ZipMember;

NpzArchive sample_archive() {
  NpzArchive archive;
  archive["pos1"] = NpyArray::from_vector<float>(testing::random_values(30, 1, -5, 5), {10, 3});
  archive["ground"] = NpyArray::from_vector<std::int32_t>(testing::random_labels(10, 2, 0, 1), {10});
  archive["mask"] = NpyArray::from_vector<bool>({true, false, true}, {3});
  archive["big"] = NpyArray::from_vector<double>(std::vector<double>(5000, 0.25), {5000});
  return archive;
}

void expect_same(const NpzArchive& a, const NpzArchive& b) {
  ASSERT_EQ(a.size(), b.size());
  for (const auto& [key, array] : a) {
    SCOPED_TRACE(key);
    ASSERT_EQ(b.count(key), 1u);
    EXPECT_EQ(b.at(key).dtype, array.dtype);
    EXPECT_EQ(b.at(key).shape, array.shape);
    EXPECT_EQ(b.at(key).bytes, array.bytes);
  }
}

TEST(Npz, RoundTripsDeflatedMembers) {
  testing::TempDir dir;
  write_npz(dir.file("a.npz"), sample_archive(), true);
  expect_same(sample_archive(), read_npz(dir.file("a.npz")));
  EXPECT_EQ(testing::zip_methods(testing::read_bytes(dir.file("a.npz"))), (std::vector<int>{8, 8, 8, 8}));
}

TEST(Npz, RoundTripsStoredMembers) {
  testing::TempDir dir;
  write_npz(dir.file("a.npz"), sample_archive(), false);
  expect_same(sample_archive(), read_npz(dir.file("a.npz")));
  EXPECT_EQ(testing::zip_methods(testing::read_bytes(dir.file("a.npz"))), (std::vector<int>{0, 0, 0, 0}));
}

TEST(Npz, StoresMembersUnderNpySuffixedNames) {
  const std::vector<std::uint8_t> bytes = serialize_npz(sample_archive(), false);
  const std::string text(bytes.begin(), bytes.end());
  EXPECT_NE(text.find("pos1.npy"), std::string::npos);
  EXPECT_NE(text.find("ground.npy"), std::string::npos);
}

TEST(Npz, ReadsAHandBuiltArchiveWithStoredAndDeflatedMembers) {
  const NpyArray a = NpyArray::from_vector<float>({1, 2, 3, 4, 5, 6}, {2, 3});
  const NpyArray b = NpyArray::from_vector<std::int64_t>({7, 8}, {2});
  const std::vector<std::uint8_t> zip = testing::zip_bytes(
      {ZipMember{"a.npy", serialize_npy(a), false, false}, ZipMember{"b.npy", serialize_npy(b), true, false}});
  const NpzArchive archive = parse_npz(zip.data(), zip.size(), "x.npz");
  expect_same(NpzArchive{{"a", a}, {"b", b}}, archive);
}

TEST(Npz, ReadsZip64LocalHeadersAsNumpySavezWrites) {
  const NpyArray a = NpyArray::from_vector<float>(testing::random_values(300, 3, 0, 1), {100, 3});
  for (bool deflate : {false, true}) {
    SCOPED_TRACE(deflate);
    const std::vector<std::uint8_t> zip = testing::zip_bytes({ZipMember{"pos1.npy", serialize_npy(a), deflate, true}});
    expect_same(NpzArchive{{"pos1", a}}, parse_npz(zip.data(), zip.size(), "x.npz"));
  }
}

TEST(Npz, KeepsNamesWithoutNpySuffix) {
  const NpyArray a = NpyArray::from_vector<std::uint8_t>({1}, {1});
  const std::vector<std::uint8_t> zip = testing::zip_bytes({ZipMember{"raw", serialize_npy(a), false, false}});
  EXPECT_EQ(parse_npz(zip.data(), zip.size(), "x.npz").count("raw"), 1u);
}

TEST(Npz, RoundTripsAnEmptyArchive) {
  testing::TempDir dir;
  write_npz(dir.file("e.npz"), {});
  EXPECT_TRUE(read_npz(dir.file("e.npz")).empty());
}

TEST(Npz, RejectsGarbageBytes) {
  const std::vector<std::uint8_t> garbage = testing::to_bytes(std::string(200, 'z'));
  EXPECT_FILE_ERROR(parse_npz(garbage.data(), garbage.size(), "g.npz"), "g.npz", "not a valid .npz (zip) archive");
}

TEST(Npz, RejectsAnEmptyFile) {
  testing::TempDir dir;
  testing::write_text(dir.file("e.npz"), "");
  EXPECT_FILE_ERROR(read_npz(dir.file("e.npz")), dir.file("e.npz"), "empty file");
}

TEST(Npz, RejectsATruncatedArchive) {
  std::vector<std::uint8_t> bytes = serialize_npz(sample_archive(), true);
  bytes.resize(bytes.size() / 2);
  EXPECT_FILE_ERROR(parse_npz(bytes.data(), bytes.size(), "t.npz"), "t.npz", "not a valid .npz (zip) archive");
}

TEST(Npz, RejectsAMemberWithABadCrc) {
  const NpyArray a = NpyArray::from_vector<float>({1, 2, 3}, {3});
  std::vector<std::uint8_t> zip = testing::zip_bytes({ZipMember{"a.npy", serialize_npy(a), false, false}});
  zip[30 + 5 + 70] ^= 0x40;  // a data byte of the stored member
  EXPECT_FILE_ERROR(parse_npz(zip.data(), zip.size(), "c.npz"), "c.npz", "member 'a.npy'");
}

TEST(Npz, RejectsAMemberThatIsNotNpy) {
  const std::vector<std::uint8_t> zip = testing::zip_bytes({ZipMember{"a.npy", testing::to_bytes("hello"), true, false}});
  EXPECT_FILE_ERROR(parse_npz(zip.data(), zip.size(), "m.npz"), "m.npz", "member 'a.npy': not a .npy file");
}

TEST(Npz, RejectsATruncatedMemberNpy) {
  std::vector<std::uint8_t> npy = serialize_npy(NpyArray::from_vector<float>({1, 2, 3, 4}, {4}));
  npy.resize(npy.size() - 3);
  const std::vector<std::uint8_t> zip = testing::zip_bytes({ZipMember{"pos1.npy", npy, true, false}});
  EXPECT_FILE_ERROR(parse_npz(zip.data(), zip.size(), "m.npz"), "m.npz", "member 'pos1.npy': truncated .npy data");
}

TEST(Npz, RejectsDuplicateArrays) {
  const std::vector<std::uint8_t> npy = serialize_npy(NpyArray::from_vector<float>({1}, {1}));
  const std::vector<std::uint8_t> zip =
      testing::zip_bytes({ZipMember{"a.npy", npy, false, false}, ZipMember{"a", npy, false, false}});
  EXPECT_FILE_ERROR(parse_npz(zip.data(), zip.size(), "d.npz"), "d.npz", "array 'a' appears twice");
}

TEST(Npz, ReadRejectsMissingFileAndDirectory) {
  testing::TempDir dir;
  EXPECT_FILE_ERROR(read_npz(dir.file("none.npz")), dir.file("none.npz"), "no such file");
  EXPECT_FILE_ERROR(read_npz(dir.path()), dir.path(), "is a directory");
}

}  // namespace
}  // namespace sceneflow::io
