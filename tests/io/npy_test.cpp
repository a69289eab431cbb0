#include "sceneflow/io/npy.hpp"

#include <gtest/gtest.h>

#include <numeric>

#include "io_test_support.hpp"

namespace sceneflow::io {
namespace {

using testing::npy_bytes;
using testing::raw_bytes;

NpyArray parse(const std::vector<std::uint8_t>& bytes) { return parse_npy(bytes.data(), bytes.size(), "a.npy"); }

template <typename T>
void expect_round_trip(std::vector<T> values, std::vector<std::int64_t> shape) {
  const NpyArray array = NpyArray::from_vector(values, shape);
  const NpyArray back = parse(serialize_npy(array));
  EXPECT_EQ(back.dtype, array.dtype);
  EXPECT_EQ(back.shape, shape);
  EXPECT_EQ(back.bytes, array.bytes);
}

TEST(Npy, RoundTripsEverySupportedDtype) {
  expect_round_trip<bool>({true, false, true, true, false, false}, {2, 3});
  expect_round_trip<std::uint8_t>({0, 7, 255, 128}, {4});
  expect_round_trip<std::int32_t>({-5, 0, 2147483647, -2147483647 - 1}, {2, 2});
  expect_round_trip<std::int64_t>({-9000000000LL, 1, 2, 3, 4, 5}, {3, 2});
  expect_round_trip<float>({1.5f, -0.25f, 3e38f, 1e-40f, 0.0f, -0.0f}, {1, 2, 3});
  expect_round_trip<double>({1e300, -2.5, 0.1}, {3, 1});
}

TEST(Npy, SerializesTheHeaderNumpyWrites) {
  const NpyArray array = NpyArray::from_vector<float>({1, 2, 3, 4, 5, 6}, {2, 3});
  const std::vector<std::uint8_t> expected =
      npy_bytes("{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3), }", raw_bytes<float>({1, 2, 3, 4, 5, 6}));
  EXPECT_EQ(serialize_npy(array), expected);
  EXPECT_EQ(expected.size() - 24, 128u);  // 71 header bytes padded: data starts on a 64-byte boundary
}

TEST(Npy, SerializesOneDimensionalShapeWithTrailingComma) {
  const std::vector<std::uint8_t> bytes = serialize_npy(NpyArray::from_vector<std::int32_t>({4, 5}, {2}));
  const std::string text(bytes.begin(), bytes.end());
  EXPECT_NE(text.find("'descr': '<i4'"), std::string::npos);
  EXPECT_NE(text.find("'shape': (2,)"), std::string::npos);
}

TEST(Npy, ParsesScalarAndEmptyShapes) {
  const NpyArray scalar = parse(npy_bytes("{'descr': '<f8', 'fortran_order': False, 'shape': (), }",
                                          raw_bytes<double>({2.5})));
  EXPECT_TRUE(scalar.shape.empty());
  EXPECT_EQ(scalar.numel(), 1);
  EXPECT_EQ(scalar.to_float32(), std::vector<float>{2.5f});
  const NpyArray empty = parse(npy_bytes("{'descr': '<f4', 'fortran_order': False, 'shape': (0, 3), }", {}));
  EXPECT_EQ(empty.shape, (std::vector<std::int64_t>{0, 3}));
  EXPECT_EQ(empty.numel(), 0);
}

TEST(Npy, ConvertsFortranOrderToCOrder2d) {
  // Column-major [[0,1,2],[3,4,5]] is stored 0,3,1,4,2,5.
  const NpyArray a = parse(npy_bytes("{'descr': '<f4', 'fortran_order': True, 'shape': (2, 3), }",
                                     raw_bytes<float>({0, 3, 1, 4, 2, 5})));
  EXPECT_EQ(a.to_float32(), (std::vector<float>{0, 1, 2, 3, 4, 5}));
}

TEST(Npy, ConvertsFortranOrderToCOrder3dAgainstNaiveIndexing) {
  const std::int64_t d0 = 3, d1 = 4, d2 = 5;
  std::vector<std::int64_t> fortran(static_cast<std::size_t>(d0 * d1 * d2));
  // Element (i,j,k) has value 100*i + 10*j + k and sits at i + d0*(j + d1*k).
  for (std::int64_t i = 0; i < d0; ++i)
    for (std::int64_t j = 0; j < d1; ++j)
      for (std::int64_t k = 0; k < d2; ++k) fortran[static_cast<std::size_t>(i + d0 * (j + d1 * k))] = 100 * i + 10 * j + k;
  const NpyArray a = parse(npy_bytes("{'descr': '<i8', 'fortran_order': True, 'shape': (3, 4, 5), }",
                                     raw_bytes(fortran)));
  const std::vector<std::int64_t> c = a.to_int64();
  for (std::int64_t i = 0; i < d0; ++i)
    for (std::int64_t j = 0; j < d1; ++j)
      for (std::int64_t k = 0; k < d2; ++k) ASSERT_EQ(c[static_cast<std::size_t>((i * d1 + j) * d2 + k)], 100 * i + 10 * j + k);
}

TEST(Npy, FortranOrderOneDimensionalAndBoolArraysAreUnchanged) {
  const NpyArray a = parse(npy_bytes("{'descr': '|b1', 'fortran_order': True, 'shape': (4,), }", {1, 0, 0, 1}));
  EXPECT_EQ(a.to_int64(), (std::vector<std::int64_t>{1, 0, 0, 1}));
}

TEST(Npy, ParsesVersion2Header) {
  const NpyArray a = parse(npy_bytes("{'descr': '<i4', 'fortran_order': False, 'shape': (3,), }",
                                     raw_bytes<std::int32_t>({7, 8, 9}), 2));
  EXPECT_EQ(a.to_int64(), (std::vector<std::int64_t>{7, 8, 9}));
}

TEST(Npy, ParsesVersion3HeaderAsVersion2) {
  const NpyArray a = parse(npy_bytes("{'descr': '<f8', 'fortran_order': False, 'shape': (2,), }",
                                     raw_bytes<double>({1.25, -4}), 3));
  EXPECT_EQ(a.to_float32(), (std::vector<float>{1.25f, -4.0f}));
}

TEST(Npy, WritesVersion2WhenTheHeaderExceeds65535Bytes) {
  NpyArray a;
  a.dtype = DType::kUInt8;
  a.shape.assign(25000, 1);  // "1, " per extent: a ~75 kB header
  a.bytes = {42};
  const std::vector<std::uint8_t> bytes = serialize_npy(a);
  EXPECT_EQ(bytes[6], 2);
  EXPECT_EQ((bytes.size() - 1) % 64, 0u);
  const NpyArray back = parse(bytes);
  EXPECT_EQ(back.shape, a.shape);
  EXPECT_EQ(back.bytes, a.bytes);
}

TEST(Npy, AcceptsDoubleQuotesAndKeysInAnyOrder) {
  const NpyArray a = parse(npy_bytes("{\"shape\": (1,2), \"fortran_order\": False, \"descr\": \"<f4\"}",
                                     raw_bytes<float>({1, 2})));
  EXPECT_EQ(a.shape, (std::vector<std::int64_t>{1, 2}));
}

TEST(Npy, RejectsBigEndianDtype) {
  const auto bytes = npy_bytes("{'descr': '>f4', 'fortran_order': False, 'shape': (1,), }", {0, 0, 0, 0});
  EXPECT_FILE_ERROR(parse(bytes), "a.npy", "big-endian dtype '>f4'");
}

TEST(Npy, RejectsUnsupportedDtype) {
  const auto bytes = npy_bytes("{'descr': '<f2', 'fortran_order': False, 'shape': (1,), }", {0, 0});
  EXPECT_FILE_ERROR(parse(bytes), "a.npy", "unsupported dtype '<f2'");
}

TEST(Npy, RejectsEachKindOfMalformedHeader) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"{'descr': '<f4', 'fortran_order': False, }", "missing key 'shape'"},
      {"{'descr': '<f4', 'shape': (1,), }", "missing key 'fortran_order'"},
      {"{'fortran_order': False, 'shape': (1,), }", "missing key 'descr'"},
      {"{'descr': '<f4', 'fortran_order': False, 'shape': (1,), 'extra': 1}", "unexpected key 'extra'"},
      {"{'descr': '<f4', 'descr': '<f4', 'fortran_order': False, 'shape': (1,)}", "'descr' appears twice"},
      {"{'descr': '<f4', 'fortran_order': False, 'shape': (1)}", "not a tuple"},
      {"{'descr': '<f4', 'fortran_order': 0, 'shape': (1,)}", "True or False"},
      {"{'descr': '<f4', 'fortran_order': False, 'shape': (-1,)}", "non-negative integers"},
      {"{'descr': '<f4', 'fortran_order': False, 'shape': [1]}", "expected '('"},
      {"{'descr': [('x', '<f4')], 'fortran_order': False, 'shape': (1,)}", "structured dtypes"},
      {"{'descr': '<f4', 'fortran_order': False, 'shape': (1,)", "expected ',' or '}'"},
      {"{'descr': '<f4 , 'fortran_order': False, 'shape': (1,)}", "expected ',' or '}'"},
      {"{'descr': '<f4', 'fortran_order': False, 'shape': (1,)} junk", "unexpected text after"},
      {"{'descr': '<f4', 'fortran_order': False, 'shape': (99999999999999999999,)}", "too large"},
      {"['descr', '<f4']", "expected '{'"},
  };
  for (const auto& [header, phrase] : cases) {
    SCOPED_TRACE(header);
    EXPECT_FILE_ERROR(parse(npy_bytes(header, raw_bytes<float>({1}))), "a.npy", phrase);
  }
}

TEST(Npy, RejectsShapeWhoseByteCountOverflows) {
  const auto bytes = npy_bytes("{'descr': '<f8', 'fortran_order': False, 'shape': (4294967296, 1024), }", {});
  EXPECT_FILE_ERROR(parse(bytes), "a.npy", "truncated .npy data");
  const auto bytes2 =
      npy_bytes("{'descr': '<f8', 'fortran_order': False, 'shape': (9223372036854775807, 9223372036854775807), }", {});
  EXPECT_FILE_ERROR(parse(bytes2), "a.npy", "too many elements");
}

TEST(Npy, RejectsTruncatedData) {
  const auto bytes = npy_bytes("{'descr': '<f4', 'fortran_order': False, 'shape': (4, 3), }", raw_bytes<float>({1, 2, 3}));
  EXPECT_FILE_ERROR(parse(bytes), "a.npy", "truncated .npy data");
}

TEST(Npy, RejectsTruncatedHeader) {
  std::vector<std::uint8_t> bytes = npy_bytes("{'descr': '<f4', 'fortran_order': False, 'shape': (1,), }", {});
  bytes.resize(30);
  EXPECT_FILE_ERROR(parse(bytes), "a.npy", "truncated .npy header");
  bytes.resize(9);
  EXPECT_FILE_ERROR(parse(bytes), "a.npy", "truncated .npy header");
}

TEST(Npy, RejectsTrailingBytes) {
  const auto bytes = npy_bytes("{'descr': '<f4', 'fortran_order': False, 'shape': (1,), }", raw_bytes<float>({1, 2}));
  EXPECT_FILE_ERROR(parse(bytes), "a.npy", "4 unexpected bytes after the .npy data");
}

TEST(Npy, RejectsGarbageBytes) {
  const std::vector<std::uint8_t> garbage = testing::to_bytes("PK\x03\x04 this is not numpy at all");
  EXPECT_FILE_ERROR(parse(garbage), "a.npy", "not a .npy file");
  EXPECT_FILE_ERROR(parse_npy(nullptr, 0, "a.npy"), "a.npy", "not a .npy file");
}

TEST(Npy, RejectsUnknownFormatVersion) {
  std::vector<std::uint8_t> bytes = npy_bytes("{'descr': '<f4', 'fortran_order': False, 'shape': (1,), }",
                                              raw_bytes<float>({1}));
  bytes[6] = 4;
  EXPECT_FILE_ERROR(parse(bytes), "a.npy", "unsupported .npy format version 4.0");
}

TEST(Npy, ToFloat32ConvertsEveryDtype) {
  EXPECT_EQ(NpyArray::from_vector<bool>({true, false}, {2}).to_float32(), (std::vector<float>{1, 0}));
  EXPECT_EQ(NpyArray::from_vector<std::uint8_t>({200}, {1}).to_float32(), std::vector<float>{200});
  EXPECT_EQ(NpyArray::from_vector<std::int32_t>({-3}, {1}).to_float32(), std::vector<float>{-3});
  EXPECT_EQ(NpyArray::from_vector<std::int64_t>({1LL << 40}, {1}).to_float32(), std::vector<float>{1099511627776.0f});
  EXPECT_EQ(NpyArray::from_vector<double>({0.5}, {1}).to_float32(), std::vector<float>{0.5f});
}

TEST(Npy, ToInt64RejectsFloatingDtypes) {
  EXPECT_THROW(NpyArray::from_vector<float>({1}, {1}).to_int64(), core::Error);
  EXPECT_EQ(NpyArray::from_vector<std::uint8_t>({9, 255}, {2}).to_int64(), (std::vector<std::int64_t>{9, 255}));
}

TEST(Npy, FromVectorRejectsAShapeThatDoesNotMatch) {
  EXPECT_THROW(NpyArray::from_vector<float>({1, 2, 3}, {2, 2}), core::Error);
  EXPECT_THROW(NpyArray::from_vector<float>({1}, {-1}), core::Error);
}

TEST(Npy, WritesAndReadsAFile) {
  testing::TempDir dir;
  const NpyArray a = NpyArray::from_vector<double>({1, 2, 3, 4}, {2, 2});
  write_npy(dir.file("x.npy"), a);
  const NpyArray back = read_npy(dir.file("x.npy"));
  EXPECT_EQ(back.bytes, a.bytes);
  EXPECT_EQ(back.shape, a.shape);
  EXPECT_EQ(back.dtype, DType::kFloat64);
}

TEST(Npy, ReadRejectsMissingFileAndDirectory) {
  testing::TempDir dir;
  EXPECT_FILE_ERROR(read_npy(dir.file("none.npy")), dir.file("none.npy"), "no such file");
  EXPECT_FILE_ERROR(read_npy(dir.path()), dir.path(), "is a directory");
}

}  // namespace
}  // namespace sceneflow::io
