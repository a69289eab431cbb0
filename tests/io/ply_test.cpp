#include "sceneflow/io/ply.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "io_test_support.hpp"

namespace sceneflow::io {
namespace {

using testing::same_points;
using testing::same_values;

core::PointCloud coloured_flow_cloud(std::int64_t n) {
  core::PointCloud c;
  c.xyz = testing::random_points(n, 31);
  c.fields["flow_x"] = testing::random_values(n, 32, -1, 1);
  c.fields["flow_y"] = testing::random_values(n, 33, -1, 1);
  c.fields["flow_z"] = testing::random_values(n, 34, -1, 1);
  c.fields["red"] = testing::random_channel(n, 35);
  c.fields["green"] = testing::random_channel(n, 36);
  c.fields["blue"] = testing::random_channel(n, 37);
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
  return parse_ply(bytes.data(), bytes.size(), "c.ply", o);
}

TEST(Ply, RoundTripsBinaryWithExtraFields) {
  testing::TempDir dir;
  const core::PointCloud c = coloured_flow_cloud(200);
  write_ply(dir.file("c.ply"), c, PlyFormat::kBinaryLittleEndian);
  expect_same_cloud(c, read_ply(dir.file("c.ply")));
}

TEST(Ply, RoundTripsAsciiWithExtraFields) {
  testing::TempDir dir;
  const core::PointCloud c = coloured_flow_cloud(200);
  write_ply(dir.file("c.ply"), c, PlyFormat::kAscii);
  expect_same_cloud(c, read_ply(dir.file("c.ply")));
}

TEST(Ply, WritesColourAsUcharAndOtherFieldsAsFloat) {
  const std::vector<std::uint8_t> bytes = serialize_ply(coloured_flow_cloud(2));
  const std::string text(bytes.begin(), bytes.end());
  const std::string header = text.substr(0, text.find("end_header"));
  EXPECT_NE(header.find("format binary_little_endian 1.0\n"), std::string::npos);
  EXPECT_NE(header.find("element vertex 2\n"), std::string::npos);
  EXPECT_NE(header.find("property float x\nproperty float y\nproperty float z\n"), std::string::npos);
  EXPECT_NE(header.find("property uchar red\n"), std::string::npos);
  EXPECT_NE(header.find("property uchar blue\n"), std::string::npos);
  EXPECT_NE(header.find("property float flow_x\n"), std::string::npos);
  // 3 floats + 3 flow floats + 3 uchar per vertex.
  EXPECT_EQ(bytes.size() - (text.find("end_header\n") + 11), 2u * (6 * 4 + 3));
}

TEST(Ply, WriterClampsAndRoundsColour) {
  core::PointCloud c;
  c.xyz = testing::random_points(3, 1);
  c.fields["red"] = {-5.0f, 127.6f, 999.0f};
  const std::vector<std::uint8_t> bytes = serialize_ply(c);
  const core::PointCloud back = parse_ply(bytes.data(), bytes.size(), "c.ply");
  EXPECT_TRUE(same_values(back.fields.at("red"), {0, 128, 255}));
}

TEST(Ply, ReadsAsciiWithCommentsTypesAndAFaceElement) {
  const core::PointCloud c = parse_text(
      "ply\r\nformat ascii 1.0\r\ncomment made by hand\r\nobj_info test\r\n"
      "element vertex 2\r\nproperty double x\r\nproperty float y\r\nproperty float32 z\r\n"
      "property uchar red\r\nproperty short s\r\nproperty int8 c\r\nproperty uint u\r\n"
      "element face 1\r\nproperty list uchar int vertex_indices\r\nend_header\r\n"
      "1.5 -2 3e2 255 -300 -7 4000000000\r\n+4 5.25 -6 0 12 1 0\r\n3 0 1 1\r\n");
  core::Points expected(2, 3);
  expected << 1.5f, -2, 300, 4, 5.25f, -6;
  EXPECT_TRUE(same_points(c.xyz, expected));
  EXPECT_TRUE(same_values(c.fields.at("red"), {255, 0}));
  EXPECT_TRUE(same_values(c.fields.at("s"), {-300, 12}));
  EXPECT_TRUE(same_values(c.fields.at("c"), {-7, 1}));
  EXPECT_TRUE(same_values(c.fields.at("u"), {4000000000.0f, 0}));
}

TEST(Ply, ReadsBinaryWithAListElementBeforeTheVertices) {
  std::string header =
      "ply\nformat binary_little_endian 1.0\nelement face 2\nproperty list uchar int idx\n"
      "element vertex 2\nproperty float x\nproperty uchar tag\nproperty float y\nproperty float z\n"
      "property list uchar float extra\nend_header\n";
  std::vector<std::uint8_t> bytes(header.begin(), header.end());
  auto put = [&](const void* p, std::size_t n) {
    const auto* b = static_cast<const std::uint8_t*>(p);
    bytes.insert(bytes.end(), b, b + n);
  };
  const std::int32_t idx[3] = {0, 1, 2};
  std::uint8_t count = 3;
  put(&count, 1), put(idx, 12);
  count = 1;
  put(&count, 1), put(idx, 4);
  const float v0[3] = {1, 2, 3}, v1[3] = {4, 5, 6}, extra[2] = {9, 9};
  std::uint8_t tag = 7;
  put(&v0[0], 4), put(&tag, 1), put(&v0[1], 8), count = 2, put(&count, 1), put(extra, 8);
  tag = 8;
  put(&v1[0], 4), put(&tag, 1), put(&v1[1], 8), count = 0, put(&count, 1);
  const core::PointCloud c = parse_ply(bytes.data(), bytes.size(), "c.ply");
  core::Points expected(2, 3);
  expected << 1, 2, 3, 4, 5, 6;
  EXPECT_TRUE(same_points(c.xyz, expected));
  EXPECT_TRUE(same_values(c.fields.at("tag"), {7, 8}));
  EXPECT_EQ(c.fields.count("extra"), 0u);
}

TEST(Ply, RejectsBigEndian) {
  EXPECT_FILE_ERROR(parse_text("ply\nformat binary_big_endian 1.0\nelement vertex 1\nend_header\n"), "c.ply",
                    "binary_big_endian PLY is not supported");
}

TEST(Ply, RejectsAFileThatIsNotPly) {
  EXPECT_FILE_ERROR(parse_text("solid cube\n"), "c.ply", "not a PLY file");
  EXPECT_FILE_ERROR(parse_text(""), "c.ply", "not a PLY file");
}

TEST(Ply, RejectsAHeaderWithoutEnd) {
  EXPECT_FILE_ERROR(parse_text("ply\nformat ascii 1.0\nelement vertex 1\n"), "c.ply", "no 'end_header'");
}

TEST(Ply, RejectsMissingCoordinate) {
  EXPECT_FILE_ERROR(parse_text("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
                               "end_header\n1 2\n"),
                    "c.ply", "no property 'z'");
}

TEST(Ply, RejectsMissingVertexElement) {
  EXPECT_FILE_ERROR(parse_text("ply\nformat ascii 1.0\nelement face 0\nend_header\n"), "c.ply", "no 'vertex' element");
}

TEST(Ply, RejectsUnknownPropertyType) {
  EXPECT_FILE_ERROR(parse_text("ply\nformat ascii 1.0\nelement vertex 1\nproperty half x\nend_header\n"), "c.ply",
                    "malformed PLY property line 'property half x'");
}

TEST(Ply, RejectsEmptyVertexElement) {
  EXPECT_FILE_ERROR(parse_text("ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\n"
                               "property float z\nend_header\n"),
                    "c.ply", "empty (0 points)");
}

TEST(Ply, RejectsTruncatedBinaryData) {
  std::vector<std::uint8_t> bytes = serialize_ply(coloured_flow_cloud(10));
  bytes.resize(bytes.size() - 1);
  EXPECT_FILE_ERROR(parse_ply(bytes.data(), bytes.size(), "c.ply"), "c.ply", "truncated PLY data");
}

TEST(Ply, RejectsAHugeVertexCount) {
  EXPECT_FILE_ERROR(parse_text("ply\nformat binary_little_endian 1.0\nelement vertex 999999999999\nproperty float x\n"
                               "property float y\nproperty float z\nend_header\n123456789012"),
                    "c.ply", "truncated PLY data: 999999999999 vertices declared");
}

TEST(Ply, RejectsTruncatedAndBadAsciiValues) {
  const std::string header =
      "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\n"
      "property uchar red\nend_header\n";
  EXPECT_FILE_ERROR(parse_text(header + "1 2 3 4\n5 6 7"), "c.ply", "row 1 has too few values");
  EXPECT_FILE_ERROR(parse_text(header + "1 2 3 4\n5 6 seven 8"), "c.ply", "bad value 'seven' for property 'z'");
  EXPECT_FILE_ERROR(parse_text(header + "1 2 3 256\n5 6 7 8"), "c.ply", "bad value '256' for property 'red'");
}

TEST(Ply, RejectsNonFiniteCoordinatesUnlessDropping) {
  const std::string text =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "property float i\nend_header\n1 2 3 0.5\nnan 0 0 0.6\n4 5 6 0.7\n";
  EXPECT_FILE_ERROR(parse_text(text), "c.ply", "the vertex element has a non-finite value at row 1");
  ReadOptions drop;
  drop.drop_non_finite = true;
  const core::PointCloud c = parse_text(text, drop);
  EXPECT_EQ(c.size(), 2);
  EXPECT_TRUE(same_values(c.fields.at("i"), {0.5f, 0.7f}));
}

TEST(Ply, RejectsMissingFileAndDirectory) {
  testing::TempDir dir;
  EXPECT_FILE_ERROR(read_ply(dir.file("x.ply")), dir.file("x.ply"), "no such file");
  EXPECT_FILE_ERROR(read_ply(dir.path()), dir.path(), "is a directory");
}

TEST(Ply, WriterRejectsBadFieldNames) {
  testing::TempDir dir;
  core::PointCloud c;
  c.xyz = testing::random_points(2, 1);
  c.fields["two words"] = {1, 2};
  EXPECT_FILE_ERROR(write_ply(dir.file("c.ply"), c), dir.file("c.ply"), "cannot be a PLY property name");
}

}  // namespace
}  // namespace sceneflow::io
