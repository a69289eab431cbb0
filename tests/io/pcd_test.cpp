#include "sceneflow/io/pcd.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "io_test_support.hpp"

namespace sceneflow::io {
namespace {

using testing::same_points;
using testing::same_values;

core::PointCloud sample(std::int64_t n, bool colour) {
  core::PointCloud c;
  c.xyz = testing::random_points(n, 41);
  c.fields["intensity"] = testing::random_values(n, 42, 0, 1);
  c.fields["time"] = testing::random_values(n, 43, -0.05f, 0.05f);
  if (colour) {
    c.fields["red"] = testing::random_channel(n, 44);
    c.fields["green"] = testing::random_channel(n, 45);
    c.fields["blue"] = testing::random_channel(n, 46);
  }
  return c;
}

void expect_same_cloud(const core::PointCloud& a, const core::PointCloud& b) {
  EXPECT_TRUE(same_points(a.xyz, b.xyz));
  ASSERT_EQ(a.fields.size(), b.fields.size());
  for (const auto& [name, values] : a.fields) {
    SCOPED_TRACE(name);
    ASSERT_EQ(b.fields.count(name), 1u);
    EXPECT_TRUE(same_values(values, b.fields.at(name)));
  }
}

core::PointCloud parse_text(const std::string& text, const ReadOptions& o = {}) {
  const std::vector<std::uint8_t> bytes = testing::to_bytes(text);
  return parse_pcd(bytes.data(), bytes.size(), "c.pcd", o);
}

TEST(Pcd, RoundTripsBinary) {
  testing::TempDir dir;
  for (bool colour : {false, true}) {
    const core::PointCloud c = sample(300, colour);
    write_pcd(dir.file("c.pcd"), c, PcdFormat::kBinary);
    expect_same_cloud(c, read_pcd(dir.file("c.pcd")));
  }
}

TEST(Pcd, RoundTripsAscii) {
  testing::TempDir dir;
  for (bool colour : {false, true}) {
    const core::PointCloud c = sample(300, colour);
    write_pcd(dir.file("c.pcd"), c, PcdFormat::kAscii);
    expect_same_cloud(c, read_pcd(dir.file("c.pcd")));
  }
}

TEST(Pcd, PacksColourIntoOnePclRgbField) {
  const std::vector<std::uint8_t> bytes = serialize_pcd(sample(2, true));
  const std::string text(bytes.begin(), bytes.end());
  EXPECT_NE(text.find("FIELDS x y z intensity time rgb\n"), std::string::npos);
  EXPECT_NE(text.find("SIZE 4 4 4 4 4 4\nTYPE F F F F F F\nCOUNT 1 1 1 1 1 1\nWIDTH 2\nHEIGHT 1\n"), std::string::npos);
  EXPECT_NE(text.find("POINTS 2\nDATA binary\n"), std::string::npos);
}

TEST(Pcd, ReadsPclAsciiWithCountsIntegerTypesPaddingAndPackedRgb) {
  // rgb 0x00ff8001 printed as PCL prints a packed float.
  std::uint32_t bits = 0x00ff8001u;
  float packed;
  std::memcpy(&packed, &bits, 4);
  char packed_text[64];
  std::snprintf(packed_text, sizeof packed_text, "%.9g", static_cast<double>(packed));
  const core::PointCloud c = parse_text(std::string("# .PCD v0.7\nVERSION 0.7\nFIELDS x y z normal label _ rgb\n"
                                                    "SIZE 4 8 4 4 2 1 4\nTYPE F F F F U I F\nCOUNT 1 1 1 3 1 1 1\n"
                                                    "WIDTH 2\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2\n"
                                                    "DATA ascii\n1 2 3 0.1 0.2 0.3 65535 0 ") +
                                        packed_text + "\n-1 -2.5 -3 0 0 1 7 0 0\n");
  core::Points expected(2, 3);
  expected << 1, 2, 3, -1, -2.5f, -3;
  EXPECT_TRUE(same_points(c.xyz, expected));
  EXPECT_TRUE(same_values(c.fields.at("normal_0"), {0.1f, 0}));
  EXPECT_TRUE(same_values(c.fields.at("normal_2"), {0.3f, 1}));
  EXPECT_TRUE(same_values(c.fields.at("label"), {65535, 7}));
  EXPECT_TRUE(same_values(c.fields.at("red"), {255, 0}));
  EXPECT_TRUE(same_values(c.fields.at("green"), {128, 0}));
  EXPECT_TRUE(same_values(c.fields.at("blue"), {1, 0}));
  EXPECT_EQ(c.fields.count("_"), 0u);
  EXPECT_EQ(c.fields.count("rgb"), 0u);
}

TEST(Pcd, ReadsBinaryWithMixedSizes) {
  const std::string header =
      "VERSION 0.7\nFIELDS x y z ring\nSIZE 8 4 4 2\nTYPE F F F U\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA binary\n";
  std::vector<std::uint8_t> bytes(header.begin(), header.end());
  const double x = 1.25;
  const float y = -2, z = 3;
  const std::uint16_t ring = 31;
  auto put = [&](const void* p, std::size_t n) {
    const auto* b = static_cast<const std::uint8_t*>(p);
    bytes.insert(bytes.end(), b, b + n);
  };
  put(&x, 8), put(&y, 4), put(&z, 4), put(&ring, 2);
  const core::PointCloud c = parse_pcd(bytes.data(), bytes.size(), "c.pcd");
  core::Points expected(1, 3);
  expected << 1.25f, -2, 3;
  EXPECT_TRUE(same_points(c.xyz, expected));
  EXPECT_TRUE(same_values(c.fields.at("ring"), {31}));
}

TEST(Pcd, RejectsBinaryCompressed) {
  EXPECT_FILE_ERROR(parse_text("FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\nPOINTS 1\nDATA binary_compressed\n"),
                    "c.pcd", "DATA binary_compressed is not supported");
}

TEST(Pcd, RejectsTruncatedBinaryData) {
  std::vector<std::uint8_t> bytes = serialize_pcd(sample(10, false));
  bytes.resize(bytes.size() - 4);
  EXPECT_FILE_ERROR(parse_pcd(bytes.data(), bytes.size(), "c.pcd"), "c.pcd", "truncated PCD data");
}

TEST(Pcd, RejectsTruncatedAsciiData) {
  EXPECT_FILE_ERROR(parse_text("FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nPOINTS 2\nDATA ascii\n1 2 3\n4 5\n"),
                    "c.pcd", "point 1 has 2 of 3 values");
}

TEST(Pcd, RejectsInconsistentHeaders) {
  EXPECT_FILE_ERROR(parse_text("FIELDS x y z\nSIZE 4 4\nTYPE F F F\nWIDTH 1\nPOINTS 1\nDATA ascii\n1 2 3\n"), "c.pcd",
                    "SIZE lists 2 values but FIELDS names 3");
  EXPECT_FILE_ERROR(
      parse_text("FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nHEIGHT 2\nPOINTS 3\nDATA ascii\n1 2 3\n"), "c.pcd",
      "POINTS is 3 but WIDTH x HEIGHT is 2 x 2");
  EXPECT_FILE_ERROR(parse_text("FIELDS x y z\nSIZE 4 4 2\nTYPE F F F\nPOINTS 1\nDATA ascii\n1 2 3\n"), "c.pcd",
                    "field 'z' has unsupported TYPE F with SIZE 2");
  EXPECT_FILE_ERROR(parse_text("FIELDS x y\nSIZE 4 4\nTYPE F F\nPOINTS 1\nDATA ascii\n1 2\n"), "c.pcd",
                    "no field 'z'");
  EXPECT_FILE_ERROR(parse_text("FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nPOINTS 1\n"), "c.pcd", "no DATA line");
}

TEST(Pcd, RejectsGarbage) {
  EXPECT_FILE_ERROR(parse_text("\x89PNG\r\n\x1a\n garbage"), "c.pcd", "not a PCD file");
}

TEST(Pcd, RejectsAnEmptyCloud) {
  EXPECT_FILE_ERROR(parse_text("FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 0\nPOINTS 0\nDATA binary\n"), "c.pcd",
                    "empty (0 points)");
}

TEST(Pcd, RejectsBadAsciiValue) {
  EXPECT_FILE_ERROR(parse_text("FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nPOINTS 1\nDATA ascii\n1 2 zz\n"), "c.pcd",
                    "bad value 'zz' in point 0");
}

TEST(Pcd, RejectsNonFiniteCoordinatesUnlessDropping) {
  const std::string text = "FIELDS x y z i\nSIZE 4 4 4 4\nTYPE F F F F\nWIDTH 3\nHEIGHT 1\nPOINTS 3\nDATA ascii\n"
                           "nan nan nan 1\n1 2 3 2\n4 inf 6 3\n";
  EXPECT_FILE_ERROR(parse_text(text), "c.pcd", "the PCD cloud has a non-finite value at row 0");
  ReadOptions drop;
  drop.drop_non_finite = true;
  const core::PointCloud c = parse_text(text, drop);
  EXPECT_EQ(c.size(), 1);
  EXPECT_TRUE(same_values(c.fields.at("i"), {2}));
}

TEST(Pcd, RejectsMissingFileAndDirectory) {
  testing::TempDir dir;
  EXPECT_FILE_ERROR(read_pcd(dir.file("x.pcd")), dir.file("x.pcd"), "no such file");
  EXPECT_FILE_ERROR(read_pcd(dir.path()), dir.path(), "is a directory");
}

TEST(Pcd, WriterRejectsReservedFieldNames) {
  testing::TempDir dir;
  core::PointCloud c;
  c.xyz = testing::random_points(1, 1);
  c.fields["rgb"] = {1};
  EXPECT_FILE_ERROR(write_pcd(dir.file("c.pcd"), c), dir.file("c.pcd"), "cannot be written as a PCD field");
}

}  // namespace
}  // namespace sceneflow::io
