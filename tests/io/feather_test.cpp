#include "sceneflow/io/feather.hpp"

#include <flatbuffers/flatbuffers.h>
#include <gtest/gtest.h>
#include <lz4frame.h>
#include <zstd.h>

#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <optional>

#include "io_test_support.hpp"

#ifndef SCENEFLOW_IO_DATA_DIR
#define SCENEFLOW_IO_DATA_DIR "data"  // relative to tests/io when built by hand
#endif

namespace sceneflow::io {
namespace {

// The fixtures in tests/io/data were written by Apache Arrow JS
// (tests/io/data/write_feather_fixtures.mjs); the values below are the ones
// that script wrote.
std::string data_file(const std::string& name) { return std::string(SCENEFLOW_IO_DATA_DIR) + "/" + name; }

std::vector<std::uint8_t> fixture(const std::string& name) { return testing::read_bytes(data_file(name)); }

FeatherTable parse(const std::vector<std::uint8_t>& bytes, const std::string& name = "t.feather") {
  return parse_feather(bytes.data(), bytes.size(), name);
}

/// Same values, NaN equal to NaN (of either sign).
::testing::AssertionResult same(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() != b.size()) {
    return ::testing::AssertionFailure() << "sizes " << a.size() << " and " << b.size();
  }
  for (std::size_t i = 0; i < a.size(); ++i) {
    const bool equal =
        (std::isnan(a[i]) && std::isnan(b[i])) || (a[i] == b[i] && std::signbit(a[i]) == std::signbit(b[i]));
    if (!equal) return ::testing::AssertionFailure() << "row " << i << ": " << a[i] << " vs " << b[i];
  }
  return ::testing::AssertionSuccess();
}

/// Reads every column through every accessor, as a caller might; only
/// core::FileError may come out.
void read_everything(const FeatherTable& t) {
  for (const std::string& c : t.column_names()) {
    for (int accessor = 0; accessor < 4; ++accessor) {
      try {
        if (accessor == 0) t.numbers(c);
        if (accessor == 1) t.floats(c);
        if (accessor == 2) t.integers(c);
        if (accessor == 3) t.strings(c);
      } catch (const core::FileError&) {
      }
    }
  }
}

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// ---- fixtures written by Arrow JS ----

TEST(Feather, ReadsASweepWrittenByArrowJs) {
  const FeatherTable t = read_feather(data_file("sweep.feather"));
  EXPECT_EQ(t.num_rows(), 4);
  EXPECT_EQ(t.column_names(), (std::vector<std::string>{"x", "y", "z", "intensity", "timestamp", "frame"}));
  EXPECT_EQ(t.type("x"), ArrowType::kFloat32);
  EXPECT_EQ(t.type("intensity"), ArrowType::kUInt8);
  EXPECT_EQ(t.type("timestamp"), ArrowType::kTimestamp);
  EXPECT_EQ(t.type("frame"), ArrowType::kInt64);
  EXPECT_EQ(t.floats("x"), (std::vector<float>{0.5f, -1.25f, 3.0f, 0.1f}));
  EXPECT_EQ(t.floats("y"), (std::vector<float>{1, 2, 3, 4}));
  EXPECT_EQ(t.floats("z"), (std::vector<float>{-0.5f, 0, 0.25f, 7.75f}));
  EXPECT_TRUE(same(t.numbers("x"), {0.5, -1.25, 3.0, static_cast<double>(0.1f)}));
  EXPECT_EQ(t.integers("intensity"), (std::vector<std::int64_t>{0, 17, 128, 255}));
  EXPECT_EQ(t.integers("timestamp"),
            (std::vector<std::int64_t>{1700000000000000000, 1700000000100000000, 1700000000200000001, -1}));
  EXPECT_EQ(t.integers("frame"), (std::vector<std::int64_t>{-1, 0, std::int64_t{1} << 62,
                                                            std::numeric_limits<std::int64_t>::min()}));
  EXPECT_EQ(t.null_count("x"), 0);
}

TEST(Feather, ReadsEveryScalarTypeWithNulls) {
  const FeatherTable t = parse(fixture("types.feather"), "types.feather");
  EXPECT_EQ(t.num_rows(), 9);
  EXPECT_EQ(t.type("h"), ArrowType::kFloat16);
  EXPECT_EQ(t.type("i8"), ArrowType::kInt8);
  EXPECT_EQ(t.type("i16"), ArrowType::kInt16);
  EXPECT_EQ(t.type("i32"), ArrowType::kInt32);
  EXPECT_EQ(t.type("i64"), ArrowType::kInt64);
  EXPECT_EQ(t.type("u16"), ArrowType::kUInt16);
  EXPECT_EQ(t.type("u32"), ArrowType::kUInt32);
  EXPECT_EQ(t.type("u64"), ArrowType::kUInt64);
  EXPECT_EQ(t.type("f64"), ArrowType::kFloat64);
  EXPECT_EQ(t.type("flag"), ArrowType::kBool);
  EXPECT_EQ(t.type("name"), ArrowType::kUtf8);
  EXPECT_EQ(t.type("big"), ArrowType::kLargeUtf8);

  EXPECT_TRUE(same(t.numbers("i8"), {-128, 127, 0, -1, 1, 2, 3, 4, kNaN}));
  EXPECT_EQ(t.null_count("i8"), 1);
  EXPECT_EQ(t.integers("i16"), (std::vector<std::int64_t>{-32768, 32767, 0, -1, 1, 2, 3, 4, 5}));
  EXPECT_EQ(t.integers("i32"), (std::vector<std::int64_t>{-2147483648LL, 2147483647, 0, -1, 1, 2, 3, 4, 5}));
  EXPECT_EQ(t.integers("i64"), (std::vector<std::int64_t>{std::numeric_limits<std::int64_t>::min(),
                                                          std::numeric_limits<std::int64_t>::max(), 0, -1, 1, 2,
                                                          3, 4, 5}));
  EXPECT_EQ(t.integers("u16"), (std::vector<std::int64_t>{0, 65535, 1, 2, 3, 4, 5, 6, 7}));
  EXPECT_EQ(t.integers("u32"), (std::vector<std::int64_t>{0, 4294967295LL, 1, 2, 3, 4, 5, 6, 7}));
  EXPECT_TRUE(same(t.numbers("u64"), {0, 1, 9223372036854775807.0, 9223372036854775808.0, 18446744073709551615.0,
                                      2, 3, 4, 5}));
  EXPECT_TRUE(same(t.numbers("f64"), {0.1, -1e300, 0, -0.0, 1.5, 2.5, 3.5, 4.5, kNaN}));
  const std::vector<float> f64_as_float = t.floats("f64");
  EXPECT_EQ(f64_as_float[1], -std::numeric_limits<float>::infinity());  // -1e300 overflows float32
  EXPECT_EQ(f64_as_float[0], 0.1f);
  EXPECT_TRUE(same(t.numbers("flag"), {1, 0, kNaN, 1, 1, 0, 0, 1, 1}));
  EXPECT_EQ(t.strings("name"),
            (std::vector<std::string>{"a", "", "", "h\xc3\xa9llo", "lidar", "x", "yy", "zzz", "end"}));
  EXPECT_EQ(t.null_count("name"), 1);
  EXPECT_EQ(t.strings("big"), (std::vector<std::string>{"large", "", "", "utf8", "v", "w", "x", "y", "z"}));
  EXPECT_EQ(t.null_count("big"), 1);
}

TEST(Feather, DecodesFloat16Exactly) {
  const FeatherTable t = parse(fixture("types.feather"), "types.feather");
  // Bits 3C00 C100 7BFF 0001 03FF 7C00 FC00 7E00, then a null.
  const std::vector<double> expected = {1.0,      -2.5, 65504.0, std::ldexp(1.0, -24), 1023 * std::ldexp(1.0, -24),
                                        kInf,     -kInf, kNaN,   kNaN};
  EXPECT_TRUE(same(t.numbers("h"), expected));
  const std::vector<float> f = t.floats("h");
  ASSERT_EQ(f.size(), 9u);
  EXPECT_EQ(f[0], 1.0f);
  EXPECT_EQ(f[1], -2.5f);
  EXPECT_EQ(f[2], 65504.0f);
  EXPECT_EQ(f[3], 5.9604644775390625e-08f);  // smallest float16 subnormal, 2^-24
  EXPECT_EQ(f[4], 6.097555160522461e-05f);   // largest subnormal, 1023 * 2^-24
  EXPECT_TRUE(std::isinf(f[5]) && f[5] > 0);
  EXPECT_TRUE(std::isinf(f[6]) && f[6] < 0);
  EXPECT_TRUE(std::isnan(f[7]));
  EXPECT_TRUE(std::isnan(f[8]));
}

TEST(Feather, IntegersRejectNullsFloatsAndUint64AboveInt64Max) {
  const FeatherTable t = parse(fixture("types.feather"), "types.feather");
  EXPECT_FILE_ERROR(t.integers("i8"), "types.feather", "column 'i8' has a null at row 8");
  EXPECT_FILE_ERROR(t.integers("flag"), "types.feather", "column 'flag' has a null at row 2");
  EXPECT_FILE_ERROR(t.integers("f64"), "types.feather", "column 'f64' is float64, not an integer column");
  EXPECT_FILE_ERROR(t.integers("h"), "types.feather", "column 'h' is float16, not an integer column");
  EXPECT_FILE_ERROR(t.integers("u64"), "types.feather",
                    "column 'u64' row 3 holds 9223372036854775808, which does not fit int64");
  EXPECT_FILE_ERROR(t.integers("name"), "types.feather", "column 'name' is utf8, not an integer column");
}

TEST(Feather, StringsAndNumbersRejectTheOtherKind) {
  const FeatherTable t = parse(fixture("types.feather"), "types.feather");
  EXPECT_FILE_ERROR(t.strings("i32"), "types.feather", "column 'i32' is int32, not a utf8 column");
  EXPECT_FILE_ERROR(t.numbers("name"), "types.feather", "column 'name' is utf8, not a numeric column");
  EXPECT_FILE_ERROR(t.floats("big"), "types.feather", "column 'big' is large_utf8, not a numeric column");
}

TEST(Feather, MissingColumnNamesFileAndColumn) {
  const FeatherTable t = parse(fixture("sweep.feather"), "sweep.feather");
  EXPECT_FALSE(t.has_column("ring"));
  EXPECT_TRUE(t.has_column("x"));
  EXPECT_FILE_ERROR(t.type("ring"), "sweep.feather", "has no column 'ring' (columns: 'x', 'y', 'z', 'intensity'");
  EXPECT_FILE_ERROR(t.numbers("ring"), "sweep.feather", "has no column 'ring'");
  EXPECT_FILE_ERROR(t.strings("ring"), "sweep.feather", "has no column 'ring'");
}

TEST(Feather, ConcatenatesRecordBatches) {
  const FeatherTable t = parse(fixture("batches.feather"), "batches.feather");
  EXPECT_EQ(t.num_rows(), 6);
  EXPECT_EQ(t.integers("id"), (std::vector<std::int64_t>{1, 2, 3, 4, 5, 6}));
  EXPECT_EQ(t.strings("label"), (std::vector<std::string>{"one", "two", "three", "", "five", "six"}));
  EXPECT_EQ(t.null_count("label"), 1);
  EXPECT_TRUE(same(t.numbers("flag"), {1, 0, 0, 1, 1, kNaN}));
  EXPECT_EQ(t.null_count("flag"), 1);
}

TEST(Feather, ReadsTheStreamFormat) {
  const FeatherTable t = parse(fixture("batches.arrows"), "batches.arrows");
  EXPECT_EQ(t.num_rows(), 6);
  EXPECT_EQ(t.integers("id"), (std::vector<std::int64_t>{1, 2, 3, 4, 5, 6}));
  EXPECT_EQ(t.strings("label"), (std::vector<std::string>{"one", "two", "three", "", "five", "six"}));
  EXPECT_TRUE(same(t.numbers("flag"), {1, 0, 0, 1, 1, kNaN}));
}

TEST(Feather, ReadsATableWithoutRows) {
  const FeatherTable t = parse(fixture("empty.feather"));
  EXPECT_EQ(t.num_rows(), 0);
  EXPECT_EQ(t.type("x"), ArrowType::kFloat32);
  EXPECT_TRUE(t.floats("x").empty());
}

TEST(Feather, RejectsAListColumn) {
  EXPECT_FILE_ERROR(parse(fixture("list.feather"), "list.feather"), "list.feather",
                    "column 'pts' has type list, which is not supported");
}

TEST(Feather, RejectsADictionaryColumn) {
  EXPECT_FILE_ERROR(parse(fixture("dictionary.feather"), "dictionary.feather"), "dictionary.feather",
                    "column 'cls' is dictionary-encoded");
}

TEST(Feather, RejectsMissingFileAndFeatherV1) {
  testing::TempDir dir;
  EXPECT_FILE_ERROR(read_feather(dir.file("no.feather")), dir.file("no.feather"), "no such file");
  const std::vector<std::uint8_t> v1 = testing::to_bytes(std::string("FEA1\0\0\0\0FEA1", 12));
  EXPECT_FILE_ERROR(parse(v1, "old.feather"), "old.feather", "Feather v1");
  EXPECT_FILE_ERROR(parse({}, "e.feather"), "e.feather", "is empty");
}

// ---- files built here with flatbuffers::FlatBufferBuilder ----

// A minimal Arrow IPC file writer, written from the specification on the
// builder API (not the reader's Table/Verifier code), which also compresses.
namespace ipc {

constexpr flatbuffers::voffset_t slot(int k) { return static_cast<flatbuffers::voffset_t>(4 + 2 * k); }

struct FieldNode {
  std::int64_t length, null_count;
};
struct BufferSpec {
  std::int64_t offset, length;
};
struct Block {
  std::int64_t offset;
  std::int32_t metadata_length, padding;
  std::int64_t body_length;
};
static_assert(sizeof(Block) == 24 && sizeof(FieldNode) == 16 && sizeof(BufferSpec) == 16, "Arrow struct layouts");

struct Column {
  std::string name;
  std::uint8_t type_id = 0;  // union Type: 2 Int, 3 FloatingPoint, 4 Binary, 5 Utf8, 6 Bool
  std::int32_t bit_width = 0;
  bool is_signed = false;
  std::int16_t precision = 0;
  std::int64_t length = 0;
  std::int64_t null_count = 0;
  std::vector<std::vector<std::uint8_t>> buffers;
};

struct Options {
  std::int8_t codec = -1;  // -1: no BodyCompression; 0 LZ4_FRAME; 1 ZSTD
  std::function<bool(std::size_t)> store_raw;  // write buffer k with the -1 "uncompressed" prefix
  std::function<void(std::size_t, std::int64_t&)> edit_claimed;
  std::function<void(std::size_t, std::vector<std::uint8_t>&)> edit_payload;
  std::function<void(std::vector<BufferSpec>&)> edit_buffers;
  std::optional<std::int64_t> batch_length;
  std::int16_t version = 4;  // V5
  std::int16_t endianness = 0;
  int batches = 1;
  bool repeat_first_block = false;
};

std::vector<std::uint8_t> bitmap(const std::vector<bool>& bits) {
  std::vector<std::uint8_t> out((bits.size() + 7) / 8, 0);
  for (std::size_t i = 0; i < bits.size(); ++i) {
    if (bits[i]) out[i / 8] = static_cast<std::uint8_t>(out[i / 8] | (1u << (i % 8)));
  }
  return out;
}

template <typename T>
Column fixed(const std::string& name, std::uint8_t type_id, std::int32_t bits, bool is_signed,
             std::int16_t precision, const std::vector<T>& values, const std::vector<bool>& valid = {}) {
  Column c{name, type_id, bits, is_signed, precision, static_cast<std::int64_t>(values.size()), 0, {}};
  for (bool v : valid) c.null_count += v ? 0 : 1;
  c.buffers = {c.null_count > 0 ? bitmap(valid) : std::vector<std::uint8_t>{}, testing::raw_bytes(values)};
  return c;
}

Column int32s(const std::string& name, const std::vector<std::int32_t>& v, const std::vector<bool>& valid = {}) {
  return fixed(name, 2, 32, true, 0, v, valid);
}
Column int64s(const std::string& name, const std::vector<std::int64_t>& v) { return fixed(name, 2, 64, true, 0, v); }
Column float32s(const std::string& name, const std::vector<float>& v) { return fixed(name, 3, 0, false, 1, v); }
Column float16s(const std::string& name, const std::vector<std::uint16_t>& bits) {
  return fixed(name, 3, 0, false, 0, bits);
}

Column utf8(const std::string& name, const std::vector<std::string>& v, const std::vector<bool>& valid = {}) {
  Column c{name, 5, 0, false, 0, static_cast<std::int64_t>(v.size()), 0, {}};
  for (bool b : valid) c.null_count += b ? 0 : 1;
  std::vector<std::int32_t> offsets{0};
  std::string chars;
  for (const std::string& s : v) {
    chars += s;
    offsets.push_back(static_cast<std::int32_t>(chars.size()));
  }
  c.buffers = {c.null_count > 0 ? bitmap(valid) : std::vector<std::uint8_t>{}, testing::raw_bytes(offsets),
               testing::to_bytes(chars)};
  return c;
}

void put_le(std::vector<std::uint8_t>& out, std::uint64_t v, int bytes) {
  for (int i = 0; i < bytes; ++i) out.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}

std::vector<std::uint8_t> compress(std::int8_t codec, const std::vector<std::uint8_t>& raw) {
  if (codec == 0) {
    std::vector<std::uint8_t> out(LZ4F_compressFrameBound(raw.size(), nullptr));
    const std::size_t n = LZ4F_compressFrame(out.data(), out.size(), raw.data(), raw.size(), nullptr);
    EXPECT_FALSE(LZ4F_isError(n));
    out.resize(n);
    return out;
  }
  std::vector<std::uint8_t> out(ZSTD_compressBound(raw.size()));
  const std::size_t n = ZSTD_compress(out.data(), out.size(), raw.data(), raw.size(), 3);
  EXPECT_FALSE(ZSTD_isError(n));
  out.resize(n);
  return out;
}

flatbuffers::Offset<void> schema(flatbuffers::FlatBufferBuilder& b, const std::vector<Column>& columns,
                                 const Options& o) {
  std::vector<flatbuffers::Offset<void>> fields;
  for (const Column& c : columns) {
    const auto name = b.CreateString(c.name);
    const auto children = b.CreateVector(std::vector<flatbuffers::Offset<void>>{});
    auto start = b.StartTable();
    if (c.type_id == 2) {
      b.AddElement<std::int32_t>(slot(0), c.bit_width, 0);
      b.AddElement<std::uint8_t>(slot(1), c.is_signed ? 1 : 0, 0);
    } else if (c.type_id == 3) {
      b.AddElement<std::int16_t>(slot(0), c.precision, 0);
    }
    const flatbuffers::Offset<void> type(b.EndTable(start));
    start = b.StartTable();
    b.AddOffset(slot(0), name);
    b.AddElement<std::uint8_t>(slot(1), 1, 0);
    b.AddElement<std::uint8_t>(slot(2), c.type_id, 0);
    b.AddOffset(slot(3), type);
    b.AddOffset(slot(5), children);
    fields.emplace_back(b.EndTable(start));
  }
  const auto field_vector = b.CreateVector(fields);
  const auto start = b.StartTable();
  b.AddElement<std::int16_t>(slot(0), o.endianness, 0);
  b.AddOffset(slot(1), field_vector);
  return flatbuffers::Offset<void>(b.EndTable(start));
}

/// Message flatbuffer, padded so that prefix + metadata is a multiple of 8.
std::vector<std::uint8_t> encapsulate(const flatbuffers::FlatBufferBuilder& b) {
  std::size_t length = b.GetSize();
  while ((length + 8) % 8 != 0) ++length;
  std::vector<std::uint8_t> out;
  put_le(out, 0xFFFFFFFFu, 4);
  put_le(out, length, 4);
  out.insert(out.end(), b.GetBufferPointer(), b.GetBufferPointer() + b.GetSize());
  out.resize(8 + length, 0);
  return out;
}

std::vector<std::uint8_t> message(std::uint8_t header_type, const std::function<flatbuffers::Offset<void>(
                                                                  flatbuffers::FlatBufferBuilder&)>& header,
                                  std::int64_t body_length, const Options& o) {
  flatbuffers::FlatBufferBuilder b;
  b.ForceDefaults(true);
  const flatbuffers::Offset<void> h = header(b);
  const auto start = b.StartTable();
  b.AddElement<std::int16_t>(slot(0), o.version, 0);
  b.AddElement<std::uint8_t>(slot(1), header_type, 0);
  b.AddOffset(slot(2), h);
  b.AddElement<std::int64_t>(slot(3), body_length, 0);
  b.Finish(flatbuffers::Offset<void>(b.EndTable(start)));
  return encapsulate(b);
}

/// The record batch message and its body.
std::vector<std::uint8_t> record_batch(const std::vector<Column>& columns, const Options& o, Block& block,
                                       std::size_t at) {
  std::vector<FieldNode> nodes;
  std::vector<BufferSpec> specs;
  std::vector<std::uint8_t> body;
  std::size_t k = 0;
  for (const Column& c : columns) {
    nodes.push_back({c.length, c.null_count});
    for (const std::vector<std::uint8_t>& raw : c.buffers) {
      std::vector<std::uint8_t> bytes;
      if (o.codec < 0 || raw.empty()) {
        bytes = raw;
      } else {
        const bool store = o.store_raw && o.store_raw(k);
        std::int64_t claimed = store ? -1 : static_cast<std::int64_t>(raw.size());
        std::vector<std::uint8_t> payload = store ? raw : compress(o.codec, raw);
        if (o.edit_claimed) o.edit_claimed(k, claimed);
        if (o.edit_payload) o.edit_payload(k, payload);
        put_le(bytes, static_cast<std::uint64_t>(claimed), 8);
        bytes.insert(bytes.end(), payload.begin(), payload.end());
      }
      specs.push_back({static_cast<std::int64_t>(body.size()), static_cast<std::int64_t>(bytes.size())});
      body.insert(body.end(), bytes.begin(), bytes.end());
      body.resize((body.size() + 7) / 8 * 8, 0);
      ++k;
    }
  }
  if (o.edit_buffers) o.edit_buffers(specs);
  const std::int64_t length = o.batch_length ? *o.batch_length : (columns.empty() ? 0 : columns[0].length);
  std::vector<std::uint8_t> out = message(
      3,
      [&](flatbuffers::FlatBufferBuilder& b) {
        const auto node_vector = b.CreateVectorOfStructs(nodes.data(), nodes.size());
        const auto buffer_vector = b.CreateVectorOfStructs(specs.data(), specs.size());
        flatbuffers::Offset<void> compression;
        if (o.codec >= 0) {
          const auto start = b.StartTable();
          b.AddElement<std::int8_t>(slot(0), o.codec, 0);
          b.AddElement<std::int8_t>(slot(1), 0, 0);
          compression = flatbuffers::Offset<void>(b.EndTable(start));
        }
        const auto start = b.StartTable();
        b.AddElement<std::int64_t>(slot(0), length, 0);
        b.AddOffset(slot(1), node_vector);
        b.AddOffset(slot(2), buffer_vector);
        if (o.codec >= 0) b.AddOffset(slot(3), compression);
        return flatbuffers::Offset<void>(b.EndTable(start));
      },
      static_cast<std::int64_t>(body.size()), o);
  block = {static_cast<std::int64_t>(at), static_cast<std::int32_t>(out.size()), 0,
           static_cast<std::int64_t>(body.size())};
  out.insert(out.end(), body.begin(), body.end());
  return out;
}

std::vector<std::uint8_t> file(const std::vector<Column>& columns, const Options& o = {}) {
  std::vector<std::uint8_t> out = testing::to_bytes(std::string("ARROW1\0\0", 8));
  const std::vector<std::uint8_t> schema_message =
      message(1, [&](flatbuffers::FlatBufferBuilder& b) { return schema(b, columns, o); }, 0, o);
  out.insert(out.end(), schema_message.begin(), schema_message.end());
  std::vector<Block> blocks;
  for (int i = 0; i < o.batches; ++i) {
    Block block{};
    const std::vector<std::uint8_t> batch = record_batch(columns, o, block, out.size());
    out.insert(out.end(), batch.begin(), batch.end());
    blocks.push_back(block);
  }
  if (o.repeat_first_block) blocks.push_back(blocks.front());
  flatbuffers::FlatBufferBuilder b;
  b.ForceDefaults(true);
  const auto s = schema(b, columns, o);
  const auto block_vector = b.CreateVectorOfStructs(blocks.data(), blocks.size());
  const auto start = b.StartTable();
  b.AddElement<std::int16_t>(slot(0), o.version, 0);
  b.AddOffset(slot(1), s);
  b.AddOffset(slot(3), block_vector);
  b.Finish(flatbuffers::Offset<void>(b.EndTable(start)));
  out.insert(out.end(), b.GetBufferPointer(), b.GetBufferPointer() + b.GetSize());
  put_le(out, b.GetSize(), 4);
  const std::string magic = "ARROW1";
  out.insert(out.end(), magic.begin(), magic.end());
  return out;
}

}  // namespace ipc

std::vector<ipc::Column> mixed_columns() {
  return {ipc::float32s("x", {1.5f, -2.0f, 3.25f, 1e-3f, 0.0f}),
          ipc::int32s("id", {7, -8, 0, 2147483647, 5}, {true, true, false, true, true}),
          ipc::utf8("name", {"car", "", "tree", "x", "pedestrian"}, {true, false, true, true, true}),
          ipc::float16s("h", {0x3c00, 0xc100, 0x7bff, 0x0001, 0x8000})};
}

void expect_mixed_values(const FeatherTable& t) {
  EXPECT_EQ(t.num_rows(), 5);
  EXPECT_EQ(t.floats("x"), (std::vector<float>{1.5f, -2.0f, 3.25f, 1e-3f, 0.0f}));
  EXPECT_TRUE(same(t.numbers("id"), {7, -8, kNaN, 2147483647, 5}));
  EXPECT_EQ(t.strings("name"), (std::vector<std::string>{"car", "", "tree", "x", "pedestrian"}));
  EXPECT_EQ(t.null_count("name"), 1);
  EXPECT_TRUE(same(t.numbers("h"), {1.0, -2.5, 65504.0, std::ldexp(1.0, -24), -0.0}));
}

TEST(FeatherBuilt, ReadsAnUncompressedFile) { expect_mixed_values(parse(ipc::file(mixed_columns()))); }

TEST(FeatherBuilt, DecompressesLz4FrameBuffers) {
  ipc::Options o;
  o.codec = 0;
  o.batches = 2;
  const FeatherTable t = parse(ipc::file(mixed_columns(), o));
  EXPECT_EQ(t.num_rows(), 10);
  EXPECT_EQ(t.strings("name"), (std::vector<std::string>{"car", "", "tree", "x", "pedestrian", "car", "", "tree",
                                                         "x", "pedestrian"}));
  EXPECT_TRUE(same(t.numbers("id"), {7, -8, kNaN, 2147483647, 5, 7, -8, kNaN, 2147483647, 5}));
}

TEST(FeatherBuilt, DecompressesZstdBuffers) {
  ipc::Options o;
  o.codec = 1;
  expect_mixed_values(parse(ipc::file(mixed_columns(), o)));
}

TEST(FeatherBuilt, ReadsBuffersStoredUncompressedInACompressedBody) {
  for (std::int8_t codec : {0, 1}) {
    ipc::Options o;
    o.codec = codec;
    o.store_raw = [](std::size_t k) { return k % 2 == 1; };  // every other buffer behind the -1 marker
    expect_mixed_values(parse(ipc::file(mixed_columns(), o)));
    o.store_raw = [](std::size_t) { return true; };
    expect_mixed_values(parse(ipc::file(mixed_columns(), o)));
  }
}

TEST(FeatherBuilt, DecompressesALargeColumn) {
  std::vector<std::int64_t> values(100000);
  for (std::size_t i = 0; i < values.size(); ++i) values[i] = static_cast<std::int64_t>(i % 1000) - 500;
  for (std::int8_t codec : {0, 1}) {
    ipc::Options o;
    o.codec = codec;
    const std::vector<std::uint8_t> bytes = ipc::file({ipc::int64s("v", values)}, o);
    EXPECT_LT(bytes.size(), values.size());  // really compressed
    EXPECT_EQ(parse(bytes).integers("v"), values);
  }
}

TEST(FeatherBuilt, RejectsAClaimedUncompressedSizeThatDisagreesWithTheColumn) {
  for (std::int8_t codec : {0, 1}) {
    for (std::int64_t delta : {-1, 64, 1 << 20}) {
      ipc::Options o;
      o.codec = codec;
      o.edit_claimed = [delta](std::size_t k, std::int64_t& claimed) {
        if (k == 1) claimed += delta;  // x's values: 20 bytes
      };
      EXPECT_FILE_ERROR(parse(ipc::file(mixed_columns(), o), "c.feather"), "c.feather",
                        "record batch 0: column 'x' buffer 1 claims an uncompressed length of " +
                            std::to_string(20 + delta) + " bytes, but the column needs 20");
    }
  }
}

TEST(FeatherBuilt, RejectsACompressedBufferThatDecompressesShort) {
  for (std::int8_t codec : {0, 1}) {
    ipc::Options o;
    o.codec = codec;
    o.edit_claimed = [](std::size_t k, std::int64_t& claimed) {
      if (k == 1) claimed += 4;  // within the padding the reader allows, but the frame holds 20 bytes
    };
    EXPECT_FILE_ERROR(parse(ipc::file(mixed_columns(), o), "c.feather"), "c.feather", "column 'x' buffer 1");
  }
}

TEST(FeatherBuilt, RejectsACompressedBufferThatDecompressesLong) {
  for (std::int8_t codec : {0, 1}) {
    ipc::Options o;
    o.codec = codec;
    o.edit_payload = [codec](std::size_t k, std::vector<std::uint8_t>& payload) {
      if (k == 1) payload = ipc::compress(codec, std::vector<std::uint8_t>(40, 7));  // 40 bytes where 20 are claimed
    };
    EXPECT_FILE_ERROR(parse(ipc::file(mixed_columns(), o), "c.feather"), "c.feather",
                      codec == 0 ? "column 'x' buffer 1 decompresses to more than the 20 bytes it claims"
                                 : "column 'x' buffer 1 holds a ZSTD frame of 40 bytes, but claims 20");
  }
}

TEST(FeatherBuilt, RejectsCorruptCompressedData) {
  for (std::int8_t codec : {0, 1}) {
    ipc::Options o;
    o.codec = codec;
    o.edit_payload = [](std::size_t k, std::vector<std::uint8_t>& payload) {
      if (k == 1) {
        for (std::size_t i = 0; i < payload.size(); ++i) payload[i] = static_cast<std::uint8_t>(payload[i] ^ 0x5a);
      }
    };
    EXPECT_FILE_ERROR(parse(ipc::file(mixed_columns(), o), "c.feather"), "c.feather", "column 'x' buffer 1");
  }
}

TEST(FeatherBuilt, RejectsMoreOutputThanTheCodecCanProduce) {
  // 8 MiB claimed from 64 bytes: checked before anything is allocated.
  std::vector<std::int64_t> zeros(1 << 20, 0);
  for (std::int8_t codec : {0, 1}) {
    ipc::Options o;
    o.codec = codec;
    o.edit_payload = [](std::size_t, std::vector<std::uint8_t>& payload) { payload.resize(64); };
    EXPECT_FILE_ERROR(parse(ipc::file({ipc::int64s("v", zeros)}, o), "c.feather"), "c.feather",
                      "more than the codec can produce");
  }
}

TEST(FeatherBuilt, RejectsAnUnknownCodec) {
  ipc::Options o;
  o.codec = 7;
  EXPECT_FILE_ERROR(parse(ipc::file(mixed_columns(), o), "c.feather"), "c.feather",
                    "record batch 0 uses unknown compression codec 7");
}

TEST(FeatherBuilt, RejectsABufferOffsetPastTheBody) {
  ipc::Options o;
  o.edit_buffers = [](std::vector<ipc::BufferSpec>& b) { b[1].offset = b.back().offset + 8; };
  EXPECT_FILE_ERROR(parse(ipc::file(mixed_columns(), o), "x.feather"), "x.feather",
                    "column 'x' buffer 1 extends past the end of the record batch body");
  o.edit_buffers = [](std::vector<ipc::BufferSpec>& b) { b[1].offset = std::numeric_limits<std::int64_t>::max(); };
  EXPECT_FILE_ERROR(parse(ipc::file(mixed_columns(), o), "x.feather"), "x.feather",
                    "column 'x' buffer 1 extends past the end of the record batch body");
  o.edit_buffers = [](std::vector<ipc::BufferSpec>& b) { b[1].length = std::numeric_limits<std::int64_t>::max(); };
  EXPECT_FILE_ERROR(parse(ipc::file(mixed_columns(), o), "x.feather"), "x.feather",
                    "column 'x' buffer 1 extends past the end of the record batch body");
}

TEST(FeatherBuilt, RejectsNegativeBufferOffsetsAndLengths) {
  ipc::Options o;
  o.edit_buffers = [](std::vector<ipc::BufferSpec>& b) { b[3].length = -8; };
  EXPECT_FILE_ERROR(parse(ipc::file(mixed_columns(), o), "x.feather"), "x.feather",
                    "column 'id' buffer 1 has a negative offset or length (");
  o.edit_buffers = [](std::vector<ipc::BufferSpec>& b) { b[3].offset = -8; };
  EXPECT_FILE_ERROR(parse(ipc::file(mixed_columns(), o), "x.feather"), "x.feather",
                    "column 'id' buffer 1 has a negative offset or length (");
}

TEST(FeatherBuilt, RejectsABufferTooShortForTheColumn) {
  ipc::Options o;
  o.edit_buffers = [](std::vector<ipc::BufferSpec>& b) { b[1].length = 16; };  // x needs 5 * 4 bytes
  EXPECT_FILE_ERROR(parse(ipc::file(mixed_columns(), o), "x.feather"), "x.feather",
                    "column 'x' buffer 1 holds 16 bytes, but the column needs 20");
  ipc::Options stored;
  stored.codec = 0;
  stored.store_raw = [](std::size_t) { return true; };
  stored.edit_payload = [](std::size_t k, std::vector<std::uint8_t>& payload) {
    if (k == 1) payload.resize(16);
  };
  EXPECT_FILE_ERROR(parse(ipc::file(mixed_columns(), stored), "x.feather"), "x.feather",
                    "column 'x' buffer 1 holds 16 uncompressed bytes, but the column needs 20");
}

TEST(FeatherBuilt, RejectsOverlappingBuffers) {
  ipc::Options o;
  o.edit_buffers = [](std::vector<ipc::BufferSpec>& b) { b[3] = b[1]; };
  EXPECT_FILE_ERROR(parse(ipc::file(mixed_columns(), o), "x.feather"), "x.feather", "overlaps column 'x' buffer 1");
}

TEST(FeatherBuilt, RejectsARepeatedRecordBatchBlock) {
  ipc::Options o;
  o.repeat_first_block = true;
  EXPECT_FILE_ERROR(parse(ipc::file(mixed_columns(), o), "x.feather"), "x.feather", "overlapping record batches");
}

TEST(FeatherBuilt, RejectsATrillionRows) {
  ipc::Options o;
  o.batch_length = 1000000000000;
  EXPECT_FILE_ERROR(parse(ipc::file(mixed_columns(), o), "x.feather"), "x.feather",
                    "record batch 0 has 1000000000000 rows, which would make more than 2147483648 rows");
  std::vector<ipc::Column> columns = mixed_columns();
  columns[1].length = 1000000000000;  // a field node that disagrees with its batch
  EXPECT_FILE_ERROR(parse(ipc::file(columns), "x.feather"), "x.feather",
                    "column 'id' has 1000000000000 rows, but the record batch has 5");
}

TEST(FeatherBuilt, RejectsANegativeRowCount) {
  ipc::Options o;
  o.batch_length = -1;
  EXPECT_FILE_ERROR(parse(ipc::file(mixed_columns(), o), "x.feather"), "x.feather", "negative row count -1");
}

TEST(FeatherBuilt, RejectsANullCountTheBitmapDoesNotHave) {
  std::vector<ipc::Column> columns = mixed_columns();
  columns[1].null_count = 2;
  EXPECT_FILE_ERROR(parse(ipc::file(columns), "x.feather"), "x.feather",
                    "column 'id' has a null count of 2, but its validity bitmap has 1 nulls");
  columns[1].null_count = 6;
  EXPECT_FILE_ERROR(parse(ipc::file(columns), "x.feather"), "x.feather",
                    "column 'id' has a null count of 6 for 5 rows");
}

TEST(FeatherBuilt, RejectsBadStringOffsets) {
  std::vector<ipc::Column> columns = {ipc::utf8("s", {"ab", "c", "d"})};
  columns[0].buffers[1] = testing::raw_bytes(std::vector<std::int32_t>{0, 2, 1, 4});
  EXPECT_FILE_ERROR(parse(ipc::file(columns), "x.feather"), "x.feather",
                    "column 's' has decreasing string offsets at row 1");
  columns[0].buffers[1] = testing::raw_bytes(std::vector<std::int32_t>{0, 2, 3, 1000});
  EXPECT_FILE_ERROR(parse(ipc::file(columns), "x.feather"), "x.feather",
                    "column 's' buffer 2 holds 4 bytes, but the column needs 1000");
  columns[0].buffers[1] = testing::raw_bytes(std::vector<std::int32_t>{-4, 2, 3, 4});
  EXPECT_FILE_ERROR(parse(ipc::file(columns), "x.feather"), "x.feather", "negative first string offset -4");
}

TEST(FeatherBuilt, RejectsUnsupportedTypesNamingTheColumn) {
  std::vector<ipc::Column> columns = mixed_columns();
  columns[2].type_id = 4;  // Binary
  EXPECT_FILE_ERROR(parse(ipc::file(columns), "x.feather"), "x.feather",
                    "column 'name' has type binary, which is not supported");
  columns = mixed_columns();
  columns[1].bit_width = 24;
  EXPECT_FILE_ERROR(parse(ipc::file(columns), "x.feather"), "x.feather",
                    "column 'id' has type int24, which is not supported");
}

TEST(FeatherBuilt, RejectsBigEndianDataAndOldMetadata) {
  ipc::Options o;
  o.endianness = 1;
  EXPECT_FILE_ERROR(parse(ipc::file(mixed_columns(), o), "x.feather"), "x.feather", "big-endian");
  o = {};
  o.version = 2;  // V3
  EXPECT_FILE_ERROR(parse(ipc::file(mixed_columns(), o), "x.feather"), "x.feather",
                    "metadata version V3, older than V4");
}

TEST(FeatherBuilt, LooksUpADuplicatedNameAsAnError) {
  std::vector<ipc::Column> columns = {ipc::int32s("a", {1}), ipc::int32s("a", {2}), ipc::int32s("b", {3})};
  const FeatherTable t = parse(ipc::file(columns), "d.feather");
  EXPECT_EQ(t.integers("b"), (std::vector<std::int64_t>{3}));
  EXPECT_FILE_ERROR(t.integers("a"), "d.feather", "has more than one column named 'a'");
}

// ---- damaged files ----

TEST(FeatherDamage, RejectsBadMagic) {
  std::vector<std::uint8_t> bytes = fixture("sweep.feather");
  bytes[0] = 'X';
  EXPECT_FILE_ERROR(parse(bytes, "m.feather"), "m.feather", "is not an Arrow IPC file or stream");
  bytes = fixture("sweep.feather");
  bytes[bytes.size() - 1] = 'X';
  EXPECT_FILE_ERROR(parse(bytes, "m.feather"), "m.feather", "does not end with the Arrow file magic 'ARROW1'");
}

TEST(FeatherDamage, RejectsACorruptedFooterLength) {
  const std::vector<std::uint8_t> good = fixture("sweep.feather");
  const std::size_t at = good.size() - 10;
  std::int32_t footer = 0;
  std::memcpy(&footer, good.data() + at, 4);
  for (const std::int32_t bad : {0, -1, -2147483647 - 1, 2147483647, static_cast<std::int32_t>(good.size())}) {
    std::vector<std::uint8_t> bytes = good;
    std::memcpy(bytes.data() + at, &bad, 4);
    EXPECT_FILE_ERROR(parse(bytes, "f.feather"), "f.feather", "has an invalid footer length");
  }
  for (const std::int32_t bad : {footer - 8, footer + 8, footer - 1, footer + 1}) {
    std::vector<std::uint8_t> bytes = good;
    std::memcpy(bytes.data() + at, &bad, 4);
    EXPECT_FILE_ERROR(parse(bytes, "f.feather"), "f.feather", "footer");
  }
}

TEST(FeatherDamage, EveryTruncatedFileIsAFileError) {
  ipc::Options lz4;
  lz4.codec = 0;
  const std::vector<std::vector<std::uint8_t>> files = {fixture("sweep.feather"), fixture("types.feather"),
                                                        fixture("batches.feather"), ipc::file(mixed_columns(), lz4)};
  for (const std::vector<std::uint8_t>& file : files) {
    for (std::size_t cut = 0; cut < file.size(); ++cut) {
      const std::vector<std::uint8_t> head(file.begin(), file.begin() + static_cast<std::ptrdiff_t>(cut));
      try {
        parse(head, "cut.feather");
        ADD_FAILURE() << "a file cut to " << cut << " of " << file.size() << " bytes parsed";
      } catch (const core::FileError& e) {
        EXPECT_NE(std::string(e.what()).find("cut.feather: "), std::string::npos);
        EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
      }
    }
  }
}

TEST(FeatherDamage, EveryTruncatedStreamIsAFileErrorOrFewerRows) {
  const std::vector<std::uint8_t> stream = fixture("batches.arrows");
  for (std::size_t cut = 0; cut < stream.size(); ++cut) {
    const std::vector<std::uint8_t> head(stream.begin(), stream.begin() + static_cast<std::ptrdiff_t>(cut));
    try {
      const FeatherTable t = parse(head, "cut.arrows");
      EXPECT_LE(t.num_rows(), 6);  // a stream may end after any whole message
      read_everything(t);
    } catch (const core::FileError&) {
    }
  }
}

TEST(FeatherDamage, EveryCorruptedByteGivesAFileErrorOrATable) {
  ipc::Options zstd;
  zstd.codec = 1;
  const std::vector<std::vector<std::uint8_t>> files = {fixture("batches.arrows"), ipc::file(mixed_columns(), zstd)};
  for (const std::vector<std::uint8_t>& file : files) {
    std::vector<std::uint8_t> bytes = file;
    for (std::size_t at = 0; at < bytes.size(); ++at) {
      bytes[at] = static_cast<std::uint8_t>(~bytes[at]);
      try {
        read_everything(parse(bytes, "flip.feather"));
      } catch (const core::FileError&) {
      }
      bytes[at] = file[at];
    }
  }
}

}  // namespace
}  // namespace sceneflow::io
