#include "sceneflow/io/feather.hpp"

#include <flatbuffers/flatbuffers.h>
#include <lz4frame.h>
#include <zstd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <new>
#include <type_traits>
#include <unordered_map>
#include <utility>

#include "file_buffer.hpp"
#include "sceneflow/core/error.hpp"

// Layouts follow the Arrow columnar format and its IPC file format
// (Schema.fbs, Message.fbs, File.fbs). The flatbuffers are read with the
// schema-less flatbuffers::Table API, so the vtable slots are spelled out
// below; every table is verified before any field of it is read.

namespace sceneflow::io {

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "sceneflow::io assumes a little-endian host");

namespace detail {

/// One decoded column: the record batches' values back to back.
struct FeatherColumn {
  std::string name;
  ArrowType type = ArrowType::kInt8;
  /// Bytes per value in `values` (1 for bool, which holds one 0/1 byte per
  /// row); for strings, bytes per offset in the file (4 or 8).
  std::size_t width = 0;
  std::int64_t rows = 0;
  std::int64_t nulls = 0;
  std::vector<std::uint8_t> values;
  /// One byte per row, 1 = valid; empty while no row is null.
  std::vector<std::uint8_t> valid;
  /// Strings: rows + 1 offsets into chars, starting at 0.
  std::vector<std::int64_t> offsets{0};
  std::string chars;
};

}  // namespace detail

constexpr std::size_t kAmbiguousColumn = std::numeric_limits<std::size_t>::max();

struct FeatherTable::Data {
  std::string name;
  std::int64_t rows = 0;
  std::vector<detail::FeatherColumn> columns;
  /// Column index by name; kAmbiguousColumn when the name repeats.
  std::unordered_map<std::string, std::size_t> index;
};

namespace {

using detail::FeatherColumn;
using flatbuffers::voffset_t;
using Table = flatbuffers::Table;

// Field k of a table (in .fbs declaration order, a union taking two fields:
// its type byte, then its value) has vtable slot 4 + 2k.
constexpr voffset_t slot(int k) { return static_cast<voffset_t>(4 + 2 * k); }

// File.fbs: table Footer
constexpr voffset_t kFooterVersion = slot(0);
constexpr voffset_t kFooterSchema = slot(1);
constexpr voffset_t kFooterDictionaries = slot(2);
constexpr voffset_t kFooterRecordBatches = slot(3);
// Schema.fbs: table Schema, table Field and the type tables read here
constexpr voffset_t kSchemaEndianness = slot(0);
constexpr voffset_t kSchemaFields = slot(1);
constexpr voffset_t kFieldName = slot(0);
constexpr voffset_t kFieldNullable = slot(1);
constexpr voffset_t kFieldTypeType = slot(2);
constexpr voffset_t kFieldType = slot(3);
constexpr voffset_t kFieldDictionary = slot(4);
constexpr voffset_t kFieldChildren = slot(5);
constexpr voffset_t kIntBitWidth = slot(0);
constexpr voffset_t kIntIsSigned = slot(1);
constexpr voffset_t kFloatingPointPrecision = slot(0);
// Message.fbs: table Message, table RecordBatch, table BodyCompression
constexpr voffset_t kMessageVersion = slot(0);
constexpr voffset_t kMessageHeaderType = slot(1);
constexpr voffset_t kMessageHeader = slot(2);
constexpr voffset_t kMessageBodyLength = slot(3);
constexpr voffset_t kBatchLength = slot(0);
constexpr voffset_t kBatchNodes = slot(1);
constexpr voffset_t kBatchBuffers = slot(2);
constexpr voffset_t kBatchCompression = slot(3);
constexpr voffset_t kCompressionCodec = slot(0);
constexpr voffset_t kCompressionMethod = slot(1);

// Struct sizes: FieldNode {length: long, null_count: long}, Buffer {offset:
// long, length: long}, Block {offset: long, metaDataLength: int, pad,
// bodyLength: long}.
constexpr std::size_t kFieldNodeSize = 16;
constexpr std::size_t kBufferSize = 16;
constexpr std::size_t kBlockSize = 24;

// union Type
enum TypeId : std::uint8_t {
  kTypeNone = 0,
  kTypeInt = 2,
  kTypeFloatingPoint = 3,
  kTypeUtf8 = 5,
  kTypeBool = 6,
  kTypeTimestamp = 10,
  kTypeLargeUtf8 = 20,
};
const char* const kTypeNames[] = {
    "none",       "null",         "int",          "floating point",  "binary",          "utf8",
    "bool",       "decimal",      "date",         "time",            "timestamp",       "interval",
    "list",       "struct",       "union",        "fixed-size binary", "fixed-size list", "map",
    "duration",   "large binary", "large utf8",   "large list",      "run-end encoded", "binary view",
    "utf8 view",  "list view",    "large list view"};

// union MessageHeader
constexpr std::uint8_t kHeaderSchema = 1;
constexpr std::uint8_t kHeaderDictionaryBatch = 2;
constexpr std::uint8_t kHeaderRecordBatch = 3;
// enum MetadataVersion (V1 = 0): V4 and V5 are the versions of Arrow >= 0.8.
constexpr std::int16_t kMetadataV4 = 3;
constexpr std::int16_t kMetadataV5 = 4;
constexpr std::int16_t kEndiannessBig = 1;
constexpr std::int16_t kPrecisionHalf = 0;
constexpr std::int16_t kPrecisionSingle = 1;
constexpr std::int16_t kPrecisionDouble = 2;
constexpr std::int8_t kCodecLz4Frame = 0;
constexpr std::int8_t kCodecZstd = 1;
constexpr std::int8_t kNoCompression = -1;
constexpr std::int8_t kMethodBuffer = 0;

constexpr char kMagic[] = "ARROW1";
constexpr std::size_t kMagicSize = 6;
constexpr std::size_t kHeaderSize = 8;    // magic + 2 bytes padding
constexpr std::size_t kTrailerSize = 10;  // int32 footer length + magic
constexpr std::uint32_t kContinuation = 0xFFFFFFFFu;

// Root offset, vtable offset and the two vtable header fields.
constexpr std::size_t kMinFlatbufferSize =
    sizeof(flatbuffers::uoffset_t) + sizeof(flatbuffers::soffset_t) + 2 * sizeof(flatbuffers::voffset_t);
constexpr std::int64_t kMaxRows = std::int64_t{1} << 31;
constexpr std::int64_t kAlignment = 64;  // writers may pad a buffer up to this
// The most one compressed byte can expand to: an LZ4 match-length byte adds at
// most 255 output bytes; a 4-byte ZSTD RLE block yields at most 128 KiB.
constexpr std::uint64_t kLz4MaxRatio = 256;
constexpr std::uint64_t kZstdMaxRatio = 32768;

flatbuffers::Verifier::Options verifier_options() {
  flatbuffers::Verifier::Options o;
  o.max_depth = 16;  // Message -> RecordBatch -> BodyCompression is the deepest read here
  o.max_tables = 1u << 20;
  o.check_alignment = true;
  return o;
}

template <typename T>
T load(const std::uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof v);  // file bytes need not be aligned
  return v;
}

[[noreturn]] void fail(const std::string& name, const std::string& what) { throw core::FileError(name, what); }

/// A name from the file made safe for a one-line message: quoted, control
/// bytes escaped, long names cut.
std::string quoted(const std::string& s) {
  std::string out = "'";
  for (std::size_t i = 0; i < s.size() && i < 64; ++i) {
    const auto c = static_cast<unsigned char>(s[i]);
    if (c < 0x20 || c == 0x7f) {
      static const char kHex[] = "0123456789abcdef";
      out += "\\x";
      out += kHex[c >> 4];
      out += kHex[c & 15];
    } else {
      out += static_cast<char>(c);
    }
  }
  if (s.size() > 64) out += "...";
  return out + "'";
}

std::string type_id_name(std::uint8_t id) {
  if (id < sizeof(kTypeNames) / sizeof(kTypeNames[0])) return kTypeNames[id];
  return "unknown type " + std::to_string(id);
}

// A flatbuffer copied into 8-byte aligned memory, so that verified scalars
// can be read in place, and a verifier over it.
class Flatbuffer {
 public:
  Flatbuffer(const std::uint8_t* bytes, std::size_t size)
      : words_((size + 7) / 8), size_(size), verifier_(base(), size, verifier_options()) {
    if (size > 0) std::memcpy(words_.data(), bytes, size);
  }
  Flatbuffer(const Flatbuffer&) = delete;
  Flatbuffer& operator=(const Flatbuffer&) = delete;

  const std::uint8_t* base() const { return reinterpret_cast<const std::uint8_t*>(words_.data()); }

  /// The verified root table, or nullptr.
  const Table* root() {
    if (size_ < kMinFlatbufferSize) return nullptr;
    const flatbuffers::uoffset_t o = verifier_.VerifyOffset(0);
    if (o == 0) return nullptr;
    return reinterpret_cast<const Table*>(base() + o);
  }

  bool start(const Table* t) { return t->VerifyTableStart(verifier_); }
  bool end() { return verifier_.EndTable(); }

  template <typename T>
  bool scalar(const Table* t, voffset_t field) {
    return t->VerifyField<T>(verifier_, field, sizeof(T));
  }

  bool string(const Table* t, voffset_t field) {
    return t->VerifyOffset(verifier_, field) &&
           verifier_.VerifyString(t->GetPointer<const flatbuffers::String*>(field));
  }

  /// A vector of `element_size`-byte elements (structs or offsets).
  bool vector(const Table* t, voffset_t field, std::size_t element_size) {
    if (!t->VerifyOffset(verifier_, field)) return false;
    const auto* v = t->GetPointer<const std::uint8_t*>(field);
    return v == nullptr || verifier_.VerifyVectorOrString(v, element_size);
  }

  /// An optional sub-table, checked by `verify` when present.
  template <typename Verify>
  bool table(const Table* t, voffset_t field, Verify&& verify) {
    if (!t->VerifyOffset(verifier_, field)) return false;
    const auto* sub = t->GetPointer<const Table*>(field);
    return sub == nullptr || verify(sub);
  }

  /// An optional vector of tables, each checked by `verify`.
  template <typename Verify>
  bool tables(const Table* t, voffset_t field, Verify&& verify) {
    if (!vector(t, field, sizeof(flatbuffers::uoffset_t))) return false;
    const auto* v = t->GetPointer<const std::uint8_t*>(field);
    if (v == nullptr) return true;
    const flatbuffers::uoffset_t n = flatbuffers::ReadScalar<flatbuffers::uoffset_t>(v);
    for (flatbuffers::uoffset_t i = 0; i < n; ++i) {
      const std::uint8_t* element = v + sizeof(flatbuffers::uoffset_t) * (1 + std::size_t{i});
      const flatbuffers::uoffset_t o = verifier_.VerifyOffset(static_cast<std::size_t>(element - base()));
      if (o == 0 || !verify(reinterpret_cast<const Table*>(element + o))) return false;
    }
    return true;
  }

 private:
  std::vector<std::uint64_t> words_;
  std::size_t size_;
  flatbuffers::Verifier verifier_;
};

/// A verified vector of structs or offsets: element i at data + i * width.
struct VectorView {
  const std::uint8_t* data = nullptr;
  std::size_t size = 0;
};

VectorView vector_at(const Table* t, voffset_t field) {
  const auto* v = t->GetPointer<const std::uint8_t*>(field);
  if (v == nullptr) return {};
  return {v + sizeof(flatbuffers::uoffset_t), flatbuffers::ReadScalar<flatbuffers::uoffset_t>(v)};
}

const Table* table_element(const VectorView& v, std::size_t i) {
  const std::uint8_t* element = v.data + sizeof(flatbuffers::uoffset_t) * i;
  return reinterpret_cast<const Table*>(element + flatbuffers::ReadScalar<flatbuffers::uoffset_t>(element));
}

// ---- verification of the tables read below (only the fields read) ----

bool verify_type(Flatbuffer& fb, const Table* type, std::uint8_t id) {
  if (!fb.start(type)) return false;
  bool ok = true;
  if (id == kTypeInt) {
    ok = fb.scalar<std::int32_t>(type, kIntBitWidth) && fb.scalar<std::uint8_t>(type, kIntIsSigned);
  } else if (id == kTypeFloatingPoint) {
    ok = fb.scalar<std::int16_t>(type, kFloatingPointPrecision);
  }
  return ok && fb.end();
}

bool verify_field(Flatbuffer& fb, const Table* field) {
  if (!fb.start(field)) return false;
  const bool ok = fb.string(field, kFieldName) && fb.scalar<std::uint8_t>(field, kFieldNullable) &&
                  fb.scalar<std::uint8_t>(field, kFieldTypeType) &&
                  fb.table(field, kFieldType,
                           [&](const Table* t) {
                             return verify_type(fb, t, field->GetField<std::uint8_t>(kFieldTypeType, 0));
                           }) &&
                  fb.table(field, kFieldDictionary, [](const Table*) { return true; }) &&  // presence only
                  fb.vector(field, kFieldChildren, sizeof(flatbuffers::uoffset_t));         // size only
  return ok && fb.end();
}

bool verify_schema(Flatbuffer& fb, const Table* schema) {
  return fb.start(schema) && fb.scalar<std::int16_t>(schema, kSchemaEndianness) &&
         fb.tables(schema, kSchemaFields, [&](const Table* f) { return verify_field(fb, f); }) && fb.end();
}

bool verify_record_batch(Flatbuffer& fb, const Table* batch) {
  return fb.start(batch) && fb.scalar<std::int64_t>(batch, kBatchLength) &&
         fb.vector(batch, kBatchNodes, kFieldNodeSize) && fb.vector(batch, kBatchBuffers, kBufferSize) &&
         fb.table(batch, kBatchCompression,
                  [&](const Table* c) {
                    return fb.start(c) && fb.scalar<std::int8_t>(c, kCompressionCodec) &&
                           fb.scalar<std::int8_t>(c, kCompressionMethod) && fb.end();
                  }) &&
         fb.end();
}

bool verify_message(Flatbuffer& fb, const Table* message) {
  if (!fb.start(message)) return false;
  if (!fb.scalar<std::int16_t>(message, kMessageVersion) || !fb.scalar<std::uint8_t>(message, kMessageHeaderType) ||
      !fb.scalar<std::int64_t>(message, kMessageBodyLength)) {
    return false;
  }
  const std::uint8_t header_type = message->GetField<std::uint8_t>(kMessageHeaderType, 0);
  const bool ok = fb.table(message, kMessageHeader, [&](const Table* h) {
    if (header_type == kHeaderSchema) return verify_schema(fb, h);
    if (header_type == kHeaderRecordBatch) return verify_record_batch(fb, h);
    return true;  // other headers are rejected without being read
  });
  return ok && fb.end();
}

bool verify_footer(Flatbuffer& fb, const Table* footer) {
  return fb.start(footer) && fb.scalar<std::int16_t>(footer, kFooterVersion) &&
         fb.table(footer, kFooterSchema, [&](const Table* s) { return verify_schema(fb, s); }) &&
         fb.vector(footer, kFooterDictionaries, kBlockSize) && fb.vector(footer, kFooterRecordBatches, kBlockSize) &&
         fb.end();
}

void check_version(std::int16_t version, const std::string& name, const std::string& what) {
  if (version < kMetadataV4) {
    fail(name, what + " has Arrow metadata version V" + std::to_string(version + 1) +
                   ", older than V4 (Arrow 0.8), which is not supported");
  }
  if (version > kMetadataV5) {
    fail(name, what + " has unknown Arrow metadata version V" + std::to_string(version + 1));
  }
}

// ---- schema ----

struct ColumnKind {
  ArrowType type;
  std::size_t width;
};

ColumnKind column_kind(const Table* field, const std::string& column, const std::string& name) {
  const std::uint8_t id = field->GetField<std::uint8_t>(kFieldTypeType, kTypeNone);
  const Table* type = field->GetPointer<const Table*>(kFieldType);
  const std::string what = "column " + quoted(column);
  if (field->CheckField(kFieldDictionary)) {
    fail(name, what + " is dictionary-encoded (" + type_id_name(id) + " values), which is not supported");
  }
  if (id == kTypeNone || type == nullptr) fail(name, what + " has no type");
  const VectorView children = vector_at(field, kFieldChildren);
  auto unsupported = [&](const std::string& type_name) {
    return what + " has type " + type_name +
           ", which is not supported (only bool, integer, floating-point, timestamp and utf8 columns are)";
  };
  ColumnKind kind{};
  switch (id) {
    case kTypeBool: kind = {ArrowType::kBool, 1}; break;
    case kTypeUtf8: kind = {ArrowType::kUtf8, 4}; break;
    case kTypeLargeUtf8: kind = {ArrowType::kLargeUtf8, 8}; break;
    case kTypeTimestamp: kind = {ArrowType::kTimestamp, 8}; break;
    case kTypeInt: {
      const std::int32_t bits = type->GetField<std::int32_t>(kIntBitWidth, 0);
      const bool is_signed = type->GetField<std::uint8_t>(kIntIsSigned, 0) != 0;
      switch (bits) {
        case 8: kind = {is_signed ? ArrowType::kInt8 : ArrowType::kUInt8, 1}; break;
        case 16: kind = {is_signed ? ArrowType::kInt16 : ArrowType::kUInt16, 2}; break;
        case 32: kind = {is_signed ? ArrowType::kInt32 : ArrowType::kUInt32, 4}; break;
        case 64: kind = {is_signed ? ArrowType::kInt64 : ArrowType::kUInt64, 8}; break;
        default: fail(name, unsupported(std::string(is_signed ? "int" : "uint") + std::to_string(bits)));
      }
      break;
    }
    case kTypeFloatingPoint: {
      const std::int16_t precision = type->GetField<std::int16_t>(kFloatingPointPrecision, kPrecisionHalf);
      if (precision == kPrecisionHalf) {
        kind = {ArrowType::kFloat16, 2};
      } else if (precision == kPrecisionSingle) {
        kind = {ArrowType::kFloat32, 4};
      } else if (precision == kPrecisionDouble) {
        kind = {ArrowType::kFloat64, 8};
      } else {
        fail(name, unsupported("floating point of precision " + std::to_string(precision)));
      }
      break;
    }
    default: fail(name, unsupported(type_id_name(id)));
  }
  if (children.size != 0) fail(name, what + " of type " + arrow_type_name(kind.type) + " has child fields");
  return kind;
}

std::shared_ptr<FeatherTable::Data> table_from_schema(const Table* schema, const std::string& name) {
  if (schema->GetField<std::int16_t>(kSchemaEndianness, 0) == kEndiannessBig) {
    fail(name, "holds big-endian Arrow data, which is not supported");
  }
  auto data = std::make_shared<FeatherTable::Data>();
  data->name = name;
  const VectorView fields = vector_at(schema, kSchemaFields);
  data->columns.reserve(fields.size);
  for (std::size_t i = 0; i < fields.size; ++i) {
    const Table* field = table_element(fields, i);
    FeatherColumn column;
    if (const auto* s = field->GetPointer<const flatbuffers::String*>(kFieldName)) column.name = s->str();
    const ColumnKind kind = column_kind(field, column.name, name);
    column.type = kind.type;
    column.width = kind.width;
    auto [it, inserted] = data->index.emplace(column.name, i);
    if (!inserted) it->second = kAmbiguousColumn;
    data->columns.push_back(std::move(column));
  }
  return data;
}

// ---- messages ----

/// An encapsulated IPC message: optional 0xFFFFFFFF, int32 metadata length,
/// Message flatbuffer (then padding and the body, handled by the caller).
struct Message {
  std::unique_ptr<Flatbuffer> fb;
  const Table* message = nullptr;
  std::uint8_t header_type = 0;
  const Table* header = nullptr;
  std::int64_t body_length = 0;
  std::size_t metadata_end = 0;  // bytes from the message start to the end of its flatbuffer
  bool end_of_stream = false;
};

Message read_message(const std::uint8_t* p, std::size_t available, const std::string& name,
                     const std::string& what) {
  Message m;
  if (available < 4) fail(name, what + " is truncated: its metadata length is cut off");
  std::size_t prefix = 4;
  std::uint32_t word = load<std::uint32_t>(p);
  if (word == kContinuation) {
    if (available < 8) fail(name, what + " is truncated: its metadata length is cut off");
    word = load<std::uint32_t>(p + 4);
    prefix = 8;
  }
  const auto length = static_cast<std::int32_t>(word);
  if (length == 0) {
    m.end_of_stream = true;
    m.metadata_end = prefix;
    return m;
  }
  if (length < 0) fail(name, what + " has a negative metadata length " + std::to_string(length));
  if (static_cast<std::size_t>(length) > available - prefix) {
    fail(name, what + " has metadata of " + std::to_string(length) + " bytes, but only " +
                   std::to_string(available - prefix) + " bytes remain");
  }
  if (static_cast<std::uint64_t>(length) >= FLATBUFFERS_MAX_BUFFER_SIZE) fail(name, what + " metadata is too large");
  m.fb = std::make_unique<Flatbuffer>(p + prefix, static_cast<std::size_t>(length));
  m.message = m.fb->root();
  if (m.message == nullptr || !verify_message(*m.fb, m.message)) {
    fail(name, what + " has a malformed Message flatbuffer (fails verification)");
  }
  check_version(m.message->GetField<std::int16_t>(kMessageVersion, 0), name, what);
  m.header_type = m.message->GetField<std::uint8_t>(kMessageHeaderType, 0);
  m.header = m.message->GetPointer<const Table*>(kMessageHeader);
  m.body_length = m.message->GetField<std::int64_t>(kMessageBodyLength, 0);
  if (m.body_length < 0) fail(name, what + " has a negative body length " + std::to_string(m.body_length));
  if (m.header == nullptr && (m.header_type == kHeaderSchema || m.header_type == kHeaderRecordBatch)) {
    fail(name, what + " has no header");
  }
  m.metadata_end = prefix + static_cast<std::size_t>(length);
  return m;
}

// ---- record batches ----

/// A buffer's bytes: inside the file, or decompressed into `owned`.
struct Bytes {
  const std::uint8_t* data = nullptr;
  std::size_t size = 0;
  std::vector<std::uint8_t> owned;
};

std::int64_t bitmap_bytes(std::int64_t rows) { return (rows + 7) / 8; }

class BatchDecoder {
 public:
  BatchDecoder(const Table* batch, const std::uint8_t* body, std::size_t body_size, std::string name,
               std::string where)
      : body_(body), body_size_(body_size), name_(std::move(name)), where_(std::move(where)) {
    length_ = batch->GetField<std::int64_t>(kBatchLength, 0);
    nodes_ = vector_at(batch, kBatchNodes);
    buffers_ = vector_at(batch, kBatchBuffers);
    if (const Table* c = batch->GetPointer<const Table*>(kBatchCompression)) {
      codec_ = c->GetField<std::int8_t>(kCompressionCodec, kCodecLz4Frame);
      if (codec_ != kCodecLz4Frame && codec_ != kCodecZstd) {
        fail(where_ + " uses unknown compression codec " + std::to_string(codec_));
      }
      if (c->GetField<std::int8_t>(kCompressionMethod, kMethodBuffer) != kMethodBuffer) {
        fail(where_ + " uses an unsupported body compression method " +
             std::to_string(c->GetField<std::int8_t>(kCompressionMethod, kMethodBuffer)));
      }
    }
  }

  void decode(FeatherTable::Data& data) {
    if (length_ < 0) fail(where_ + " has a negative row count " + std::to_string(length_));
    if (length_ > kMaxRows - data.rows) {
      fail(where_ + " has " + std::to_string(length_) + " rows, which would make more than " +
           std::to_string(kMaxRows) + " rows in all (not supported)");
    }
    if (nodes_.size != data.columns.size()) {
      fail(where_ + " has " + std::to_string(nodes_.size) + " field nodes for " +
           std::to_string(data.columns.size()) + " columns");
    }
    std::size_t expected_buffers = 0;
    for (const FeatherColumn& c : data.columns) expected_buffers += is_string(c.type) ? 3 : 2;
    if (buffers_.size != expected_buffers) {
      fail(where_ + " has " + std::to_string(buffers_.size) + " buffers where its columns need " +
           std::to_string(expected_buffers));
    }
    labels_.clear();
    labels_.reserve(expected_buffers);
    for (const FeatherColumn& c : data.columns) {
      for (int j = 0; j < (is_string(c.type) ? 3 : 2); ++j) {
        labels_.push_back(where_ + ": column " + quoted(c.name) + " buffer " + std::to_string(j));
      }
    }
    check_buffers_disjoint();
    std::size_t next = 0;
    for (std::size_t i = 0; i < data.columns.size(); ++i) {
      FeatherColumn& c = data.columns[i];
      const std::uint8_t* node = nodes_.data + kFieldNodeSize * i;
      const auto rows = load<std::int64_t>(node);
      const auto nulls = load<std::int64_t>(node + 8);
      const std::string what = where_ + ": column " + quoted(c.name);
      if (rows != length_) {
        fail(what + " has " + std::to_string(rows) + " rows, but the record batch has " + std::to_string(length_));
      }
      if (nulls < 0 || nulls > rows) {
        fail(what + " has a null count of " + std::to_string(nulls) + " for " + std::to_string(rows) + " rows");
      }
      decode_column(c, rows, nulls, next, what);
      next += is_string(c.type) ? 3 : 2;
    }
    data.rows += length_;
  }

 private:
  static bool is_string(ArrowType t) { return t == ArrowType::kUtf8 || t == ArrowType::kLargeUtf8; }

  [[noreturn]] void fail(const std::string& what) const { throw core::FileError(name_, what); }

  std::pair<std::int64_t, std::int64_t> buffer_at(std::size_t k) const {
    const std::uint8_t* b = buffers_.data + kBufferSize * k;
    return {load<std::int64_t>(b), load<std::int64_t>(b + 8)};
  }

  // Every buffer inside the body and no two sharing bytes, so that what the
  // buffers decode to is bounded by the size of the file.
  void check_buffers_disjoint() const {
    struct Span {
      std::int64_t begin, end;
      std::size_t k;
    };
    std::vector<Span> spans;
    spans.reserve(buffers_.size);
    for (std::size_t k = 0; k < buffers_.size; ++k) {
      const auto [offset, length] = buffer_at(k);
      if (offset < 0 || length < 0) {
        fail(labels_[k] + " has a negative offset or length (" + std::to_string(offset) + ", " +
             std::to_string(length) + ")");
      }
      if (static_cast<std::uint64_t>(offset) > body_size_ ||
          static_cast<std::uint64_t>(length) > body_size_ - static_cast<std::uint64_t>(offset)) {
        fail(labels_[k] + " extends past the end of the record batch body (offset " + std::to_string(offset) +
             " + length " + std::to_string(length) + " > " + std::to_string(body_size_) + " bytes)");
      }
      if (length > 0) spans.push_back({offset, offset + length, k});
    }
    std::sort(spans.begin(), spans.end(),
              [](const Span& a, const Span& b) { return a.begin != b.begin ? a.begin < b.begin : a.k < b.k; });
    for (std::size_t i = 1; i < spans.size(); ++i) {
      if (spans[i].begin < spans[i - 1].end) {
        fail(labels_[spans[i].k] + " overlaps " + labels_[spans[i - 1].k].substr(where_.size() + 2));
      }
    }
  }

  /// Buffer k of the batch, which must hold at least `needed` bytes (after
  /// decompression: exactly `needed`, up to the alignment padding).
  Bytes fetch(std::size_t k, std::int64_t needed) const {
    const auto [offset, length] = buffer_at(k);  // inside the body: check_buffers_disjoint
    const std::uint8_t* p = body_ + offset;
    const std::string& buffer = labels_[k];
    Bytes out;
    if (codec_ == kNoCompression) {
      if (length < needed) {
        fail(buffer + " holds " + std::to_string(length) + " bytes, but the column needs " + std::to_string(needed));
      }
      out.data = p;
      out.size = static_cast<std::size_t>(length);
      return out;
    }
    if (length == 0) {
      if (needed > 0) fail(buffer + " is empty, but the column needs " + std::to_string(needed) + " bytes");
      return out;
    }
    if (length < 8) fail(buffer + " is shorter than the 8-byte uncompressed length of a compressed buffer");
    const auto claimed = load<std::int64_t>(p);
    const std::uint8_t* payload = p + 8;
    const auto payload_size = static_cast<std::size_t>(length - 8);
    if (claimed == -1) {  // stored uncompressed
      if (static_cast<std::int64_t>(payload_size) < needed) {
        fail(buffer + " holds " + std::to_string(payload_size) + " uncompressed bytes, but the column needs " +
             std::to_string(needed));
      }
      out.data = payload;
      out.size = payload_size;
      return out;
    }
    const std::int64_t padded = (needed + kAlignment - 1) / kAlignment * kAlignment;
    if (claimed < needed || claimed > padded) {
      fail(buffer + " claims an uncompressed length of " + std::to_string(claimed) +
           " bytes, but the column needs " + std::to_string(needed));
    }
    const std::uint64_t ratio = codec_ == kCodecZstd ? kZstdMaxRatio : kLz4MaxRatio;
    if (static_cast<std::uint64_t>(claimed) / ratio > payload_size) {
      fail(buffer + " claims " + std::to_string(claimed) + " bytes from " + std::to_string(payload_size) +
           " compressed bytes, more than the codec can produce");
    }
    const auto size = static_cast<std::size_t>(claimed);
    out.owned.resize(size);
    std::uint8_t spare = 0;
    std::uint8_t* dst = size > 0 ? out.owned.data() : &spare;
    if (codec_ == kCodecZstd) {
      inflate_zstd(payload, payload_size, dst, size, buffer);
    } else {
      inflate_lz4(payload, payload_size, dst, size, buffer);
    }
    out.data = out.owned.data();
    out.size = size;
    return out;
  }

  void inflate_zstd(const std::uint8_t* src, std::size_t n, std::uint8_t* dst, std::size_t size,
                    const std::string& buffer) const {
    const unsigned long long frame = ZSTD_getFrameContentSize(src, n);
    if (frame == ZSTD_CONTENTSIZE_ERROR) fail(buffer + " is not a valid ZSTD frame");
    if (frame != ZSTD_CONTENTSIZE_UNKNOWN && frame > size) {
      fail(buffer + " holds a ZSTD frame of " + std::to_string(frame) + " bytes, but claims " +
           std::to_string(size));
    }
    const std::size_t got = ZSTD_decompress(dst, size, src, n);
    if (ZSTD_isError(got)) fail(buffer + " fails ZSTD decompression: " + ZSTD_getErrorName(got));
    if (got != size) {
      fail(buffer + " decompresses to " + std::to_string(got) + " bytes, but claims " + std::to_string(size));
    }
  }

  void inflate_lz4(const std::uint8_t* src, std::size_t n, std::uint8_t* dst, std::size_t size,
                   const std::string& buffer) const {
    LZ4F_dctx* raw = nullptr;
    if (LZ4F_isError(LZ4F_createDecompressionContext(&raw, LZ4F_VERSION))) {
      fail(buffer + ": cannot create an LZ4 decompression context");
    }
    const std::unique_ptr<LZ4F_dctx, decltype(&LZ4F_freeDecompressionContext)> ctx(raw,
                                                                                    &LZ4F_freeDecompressionContext);
    std::size_t in = 0, out = 0, hint = 1;
    // Concatenated frames decode one after another (the context resets after each).
    while (in < n) {
      std::size_t src_size = n - in;
      std::size_t dst_size = size - out;
      hint = LZ4F_decompress(ctx.get(), dst + out, &dst_size, src + in, &src_size, nullptr);
      if (LZ4F_isError(hint)) fail(buffer + " fails LZ4 frame decompression: " + LZ4F_getErrorName(hint));
      if (src_size == 0 && dst_size == 0) {
        fail(buffer + " decompresses to more than the " + std::to_string(size) + " bytes it claims");
      }
      in += src_size;
      out += dst_size;
    }
    if (hint != 0) fail(buffer + " holds a truncated LZ4 frame");
    if (out != size) {
      fail(buffer + " decompresses to " + std::to_string(out) + " bytes, but claims " + std::to_string(size));
    }
  }

  void decode_validity(FeatherColumn& c, std::int64_t rows, std::int64_t nulls, std::size_t k,
                       const std::string& what) const {
    if (nulls == 0) {
      if (!c.valid.empty()) c.valid.insert(c.valid.end(), static_cast<std::size_t>(rows), 1);
      return;
    }
    const Bytes bits = fetch(k, bitmap_bytes(rows));
    if (c.valid.empty()) c.valid.assign(static_cast<std::size_t>(c.rows), 1);
    std::int64_t zeros = 0;
    for (std::int64_t i = 0; i < rows; ++i) {
      const std::uint8_t bit = (bits.data[i >> 3] >> (i & 7)) & 1;
      zeros += 1 - bit;
      c.valid.push_back(bit);
    }
    if (zeros != nulls) {
      fail(what + " has a null count of " + std::to_string(nulls) + ", but its validity bitmap has " +
           std::to_string(zeros) + " nulls");
    }
    c.nulls += nulls;
  }

  template <typename Offset>
  void decode_strings(FeatherColumn& c, std::int64_t rows, std::size_t k, const std::string& what) const {
    const Bytes offsets = fetch(k, (rows + 1) * static_cast<std::int64_t>(sizeof(Offset)));
    const auto first = static_cast<std::int64_t>(load<Offset>(offsets.data));
    if (first < 0) fail(what + " has a negative first string offset " + std::to_string(first));
    std::int64_t previous = first;
    for (std::int64_t i = 1; i <= rows; ++i) {
      const std::uint8_t* p = offsets.data + sizeof(Offset) * static_cast<std::size_t>(i);
      const auto o = static_cast<std::int64_t>(load<Offset>(p));
      if (o < previous) fail(what + " has decreasing string offsets at row " + std::to_string(i - 1));
      previous = o;
    }
    const Bytes chars = fetch(k + 1, previous);
    const std::int64_t base = c.offsets.back() - first;
    c.offsets.reserve(c.offsets.size() + static_cast<std::size_t>(rows));
    for (std::int64_t i = 1; i <= rows; ++i) {
      const std::uint8_t* p = offsets.data + sizeof(Offset) * static_cast<std::size_t>(i);
      c.offsets.push_back(base + static_cast<std::int64_t>(load<Offset>(p)));
    }
    if (previous > first) {
      c.chars.append(reinterpret_cast<const char*>(chars.data) + first, static_cast<std::size_t>(previous - first));
    }
  }

  void decode_column(FeatherColumn& c, std::int64_t rows, std::int64_t nulls, std::size_t k,
                     const std::string& what) const {
    if (rows == 0) return;  // nothing to read; the buffers' bounds are checked
    decode_validity(c, rows, nulls, k, what);
    if (c.type == ArrowType::kUtf8) {
      decode_strings<std::int32_t>(c, rows, k + 1, what);
    } else if (c.type == ArrowType::kLargeUtf8) {
      decode_strings<std::int64_t>(c, rows, k + 1, what);
    } else if (c.type == ArrowType::kBool) {
      const Bytes bits = fetch(k + 1, bitmap_bytes(rows));
      c.values.reserve(c.values.size() + static_cast<std::size_t>(rows));
      for (std::int64_t i = 0; i < rows; ++i) c.values.push_back((bits.data[i >> 3] >> (i & 7)) & 1);
    } else {
      const std::int64_t bytes = rows * static_cast<std::int64_t>(c.width);
      const Bytes values = fetch(k + 1, bytes);
      c.values.insert(c.values.end(), values.data, values.data + bytes);
    }
    c.rows += rows;
  }

  const std::uint8_t* body_;
  std::size_t body_size_;
  std::string name_;
  std::string where_;
  std::int64_t length_ = 0;
  VectorView nodes_;
  VectorView buffers_;
  std::int8_t codec_ = kNoCompression;
  std::vector<std::string> labels_;  // "record batch i: column 'x' buffer j" per buffer
};

void decode_batch(const Message& m, const std::uint8_t* body, std::size_t body_size, FeatherTable::Data& data,
                  const std::string& where) {
  BatchDecoder decoder(m.header, body, body_size, data.name, where);
  decoder.decode(data);
}

// ---- file and stream ----

std::shared_ptr<FeatherTable::Data> parse_file(const std::uint8_t* data, std::size_t size, const std::string& name) {
  if (size < kHeaderSize + kTrailerSize) {
    fail(name, "is too short for an Arrow IPC file (" + std::to_string(size) + " bytes)");
  }
  if (std::memcmp(data + size - kMagicSize, kMagic, kMagicSize) != 0) {
    fail(name, "does not end with the Arrow file magic 'ARROW1' (truncated?)");
  }
  const auto footer_length = load<std::int32_t>(data + size - kTrailerSize);
  if (footer_length <= 0 || static_cast<std::size_t>(footer_length) > size - kHeaderSize - kTrailerSize) {
    fail(name, "has an invalid footer length " + std::to_string(footer_length) + " for a file of " +
                   std::to_string(size) + " bytes");
  }
  if (static_cast<std::uint64_t>(footer_length) >= FLATBUFFERS_MAX_BUFFER_SIZE) fail(name, "has a footer too large");
  const std::size_t footer_start = size - kTrailerSize - static_cast<std::size_t>(footer_length);
  Flatbuffer fb(data + footer_start, static_cast<std::size_t>(footer_length));
  const Table* footer = fb.root();
  if (footer == nullptr || !verify_footer(fb, footer)) {
    fail(name, "has a malformed footer flatbuffer (fails verification)");
  }
  check_version(footer->GetField<std::int16_t>(kFooterVersion, 0), name, "the footer");
  const Table* schema = footer->GetPointer<const Table*>(kFooterSchema);
  if (schema == nullptr) fail(name, "has no schema in its footer");
  std::shared_ptr<FeatherTable::Data> table = table_from_schema(schema, name);
  if (vector_at(footer, kFooterDictionaries).size != 0) fail(name, "has dictionary batches, which are not supported");

  const VectorView blocks = vector_at(footer, kFooterRecordBatches);
  struct Block {
    std::uint64_t offset, metadata, body;
  };
  std::vector<Block> spans;
  spans.reserve(blocks.size);
  for (std::size_t i = 0; i < blocks.size; ++i) {
    const std::uint8_t* b = blocks.data + kBlockSize * i;
    const auto offset = load<std::int64_t>(b);
    const auto metadata = load<std::int32_t>(b + 8);
    const auto body = load<std::int64_t>(b + 16);
    // Messages lie between the 8-byte header and the footer.
    const std::uint64_t end = footer_start;
    const auto at = static_cast<std::uint64_t>(offset);
    if (offset < static_cast<std::int64_t>(kHeaderSize) || metadata <= 0 || body < 0 || at > end ||
        static_cast<std::uint64_t>(metadata) > end - at ||
        static_cast<std::uint64_t>(body) > end - at - static_cast<std::uint64_t>(metadata)) {
      fail(name, "record batch " + std::to_string(i) + " (offset " + std::to_string(offset) + ", metadata " +
                     std::to_string(metadata) + ", body " + std::to_string(body) +
                     " bytes) lies outside the data before the footer");
    }
    spans.push_back({static_cast<std::uint64_t>(offset), static_cast<std::uint64_t>(metadata),
                     static_cast<std::uint64_t>(body)});
  }
  // Distinct batches never share bytes; a footer that repeats one could
  // otherwise multiply the memory a small file decodes to.
  std::vector<Block> sorted = spans;
  std::sort(sorted.begin(), sorted.end(), [](const Block& a, const Block& b) { return a.offset < b.offset; });
  for (std::size_t i = 1; i < sorted.size(); ++i) {
    const Block& a = sorted[i - 1];
    if (sorted[i].offset < a.offset + a.metadata + a.body) {
      fail(name, "has overlapping record batches at offset " + std::to_string(sorted[i].offset));
    }
  }
  for (std::size_t i = 0; i < spans.size(); ++i) {
    const Block& b = spans[i];
    const std::string where = "record batch " + std::to_string(i);
    const Message m = read_message(data + b.offset, static_cast<std::size_t>(b.metadata), name, where);
    if (m.end_of_stream || m.header_type != kHeaderRecordBatch) fail(name, where + " is not a RecordBatch message");
    if (static_cast<std::uint64_t>(m.body_length) != b.body) {
      fail(name, where + " has a body of " + std::to_string(m.body_length) + " bytes, but the footer says " +
                     std::to_string(b.body));
    }
    decode_batch(m, data + b.offset + b.metadata, static_cast<std::size_t>(b.body), *table, where);
  }
  return table;
}

std::shared_ptr<FeatherTable::Data> parse_stream(const std::uint8_t* data, std::size_t size, const std::string& name) {
  std::shared_ptr<FeatherTable::Data> table;
  std::size_t position = 0;
  std::size_t batches = 0;
  for (std::size_t index = 0; position < size; ++index) {
    const std::string where = "stream message " + std::to_string(index);
    const Message m = read_message(data + position, size - position, name, where);
    if (m.end_of_stream) break;
    const std::size_t body_start = position + m.metadata_end;
    if (static_cast<std::uint64_t>(m.body_length) > size - body_start) {
      fail(name, where + " has a body of " + std::to_string(m.body_length) + " bytes, but only " +
                     std::to_string(size - body_start) + " bytes remain");
    }
    if (!table) {
      if (m.header_type != kHeaderSchema) fail(name, "stream does not start with a Schema message");
      table = table_from_schema(m.header, name);
    } else if (m.header_type == kHeaderRecordBatch) {
      decode_batch(m, data + body_start, static_cast<std::size_t>(m.body_length), *table,
                   "record batch " + std::to_string(batches++));
    } else if (m.header_type == kHeaderSchema) {
      fail(name, where + " is a second Schema message");
    } else if (m.header_type == kHeaderDictionaryBatch) {
      fail(name, where + " is a dictionary batch, which is not supported");
    } else {
      fail(name, where + " has unsupported message type " + std::to_string(m.header_type));
    }
    position = body_start + static_cast<std::size_t>(m.body_length);
  }
  if (!table) fail(name, "stream holds no Schema message");
  return table;
}

/// Decodes a float16 bit pattern exactly.
double half_to_double(std::uint16_t h) {
  const int exponent = (h >> 10) & 0x1f;
  const int mantissa = h & 0x3ff;
  double magnitude;
  if (exponent == 0) {
    magnitude = std::ldexp(mantissa, -24);  // zero and subnormals: m * 2^-24
  } else if (exponent == 31) {
    magnitude = mantissa == 0 ? std::numeric_limits<double>::infinity() : std::numeric_limits<double>::quiet_NaN();
  } else {
    magnitude = std::ldexp(mantissa + 1024, exponent - 25);  // (1 + m/1024) * 2^(e-15)
  }
  return (h & 0x8000) != 0 ? -magnitude : magnitude;
}

float narrow(double v) {
  if (v > std::numeric_limits<float>::max()) return std::numeric_limits<float>::infinity();
  if (v < -std::numeric_limits<float>::max()) return -std::numeric_limits<float>::infinity();
  return static_cast<float>(v);
}

template <typename T, typename Fn>
void each(const FeatherColumn& c, Fn& fn) {
  const std::uint8_t* p = c.values.data();
  for (std::size_t i = 0; i < static_cast<std::size_t>(c.rows); ++i) fn(i, load<T>(p + sizeof(T) * i));
}

/// Calls fn(row, value) with each value of a non-string column in its own C++ type.
template <typename Fn>
void visit(const FeatherColumn& c, Fn fn) {
  switch (c.type) {
    case ArrowType::kBool: each<std::uint8_t>(c, fn); break;
    case ArrowType::kInt8: each<std::int8_t>(c, fn); break;
    case ArrowType::kInt16: each<std::int16_t>(c, fn); break;
    case ArrowType::kInt32: each<std::int32_t>(c, fn); break;
    case ArrowType::kInt64:
    case ArrowType::kTimestamp: each<std::int64_t>(c, fn); break;
    case ArrowType::kUInt8: each<std::uint8_t>(c, fn); break;
    case ArrowType::kUInt16: each<std::uint16_t>(c, fn); break;
    case ArrowType::kUInt32: each<std::uint32_t>(c, fn); break;
    case ArrowType::kUInt64: each<std::uint64_t>(c, fn); break;
    case ArrowType::kFloat16: {
      auto half = [&fn](std::size_t i, std::uint16_t h) { fn(i, half_to_double(h)); };
      each<std::uint16_t>(c, half);
      break;
    }
    case ArrowType::kFloat32: each<float>(c, fn); break;
    case ArrowType::kFloat64: each<double>(c, fn); break;
    case ArrowType::kUtf8:
    case ArrowType::kLargeUtf8: break;
  }
}

bool is_floating(ArrowType t) {
  return t == ArrowType::kFloat16 || t == ArrowType::kFloat32 || t == ArrowType::kFloat64;
}

bool is_string_type(ArrowType t) { return t == ArrowType::kUtf8 || t == ArrowType::kLargeUtf8; }

}  // namespace

std::string arrow_type_name(ArrowType type) {
  switch (type) {
    case ArrowType::kBool: return "bool";
    case ArrowType::kInt8: return "int8";
    case ArrowType::kInt16: return "int16";
    case ArrowType::kInt32: return "int32";
    case ArrowType::kInt64: return "int64";
    case ArrowType::kUInt8: return "uint8";
    case ArrowType::kUInt16: return "uint16";
    case ArrowType::kUInt32: return "uint32";
    case ArrowType::kUInt64: return "uint64";
    case ArrowType::kFloat16: return "float16";
    case ArrowType::kFloat32: return "float32";
    case ArrowType::kFloat64: return "float64";
    case ArrowType::kUtf8: return "utf8";
    case ArrowType::kLargeUtf8: return "large_utf8";
    case ArrowType::kTimestamp: return "timestamp";
  }
  return "unknown";
}

FeatherTable::FeatherTable() : data_(std::make_shared<Data>()) {}

FeatherTable::FeatherTable(std::shared_ptr<const Data> data) : data_(std::move(data)) {}

namespace {

const FeatherColumn& find_column(const FeatherTable::Data& d, const std::string& column) {
  const auto it = d.index.find(column);
  if (it == d.index.end()) {
    std::string names;
    for (std::size_t i = 0; i < d.columns.size() && i < 12; ++i) {
      names += (i > 0 ? ", " : "") + quoted(d.columns[i].name);
    }
    if (d.columns.size() > 12) names += ", ...";
    throw core::FileError(d.name, "has no column " + quoted(column) + " (columns: " +
                                      (names.empty() ? std::string("none") : names) + ")");
  }
  if (it->second == kAmbiguousColumn) {
    throw core::FileError(d.name, "has more than one column named " + quoted(column));
  }
  return d.columns[it->second];
}

[[noreturn]] void wrong_type(const FeatherTable::Data& d, const FeatherColumn& c, const std::string& wanted) {
  throw core::FileError(d.name, "column " + quoted(c.name) + " is " + arrow_type_name(c.type) + ", not " + wanted);
}

template <typename Out>
std::vector<Out> as_numbers(const FeatherTable::Data& d, const std::string& column) {
  const FeatherColumn& c = find_column(d, column);
  if (is_string_type(c.type)) wrong_type(d, c, "a numeric column");
  std::vector<Out> out(static_cast<std::size_t>(c.rows));
  visit(c, [&out](std::size_t i, auto v) {
    if constexpr (std::is_same_v<Out, float> && std::is_same_v<decltype(v), double>) {
      out[i] = narrow(v);
    } else {
      out[i] = static_cast<Out>(v);
    }
  });
  if (!c.valid.empty()) {
    for (std::size_t i = 0; i < out.size(); ++i) {
      if (c.valid[i] == 0) out[i] = std::numeric_limits<Out>::quiet_NaN();
    }
  }
  return out;
}

}  // namespace

std::int64_t FeatherTable::num_rows() const { return data_->rows; }

std::vector<std::string> FeatherTable::column_names() const {
  std::vector<std::string> names;
  names.reserve(data_->columns.size());
  for (const FeatherColumn& c : data_->columns) names.push_back(c.name);
  return names;
}

bool FeatherTable::has_column(const std::string& name) const { return data_->index.count(name) != 0; }

ArrowType FeatherTable::type(const std::string& name) const { return find_column(*data_, name).type; }

std::int64_t FeatherTable::null_count(const std::string& name) const { return find_column(*data_, name).nulls; }

std::vector<double> FeatherTable::numbers(const std::string& name) const { return as_numbers<double>(*data_, name); }

std::vector<float> FeatherTable::floats(const std::string& name) const { return as_numbers<float>(*data_, name); }

std::vector<std::int64_t> FeatherTable::integers(const std::string& name) const {
  const FeatherColumn& c = find_column(*data_, name);
  if (is_string_type(c.type) || is_floating(c.type)) wrong_type(*data_, c, "an integer column");
  for (std::size_t i = 0; i < c.valid.size(); ++i) {
    if (c.valid[i] == 0) {
      throw core::FileError(data_->name, "column " + quoted(c.name) + " has a null at row " + std::to_string(i) +
                                             ", which has no integer value");
    }
  }
  std::vector<std::int64_t> out(static_cast<std::size_t>(c.rows));
  visit(c, [&](std::size_t i, auto v) {
    if constexpr (std::is_same_v<decltype(v), std::uint64_t>) {
      if (v > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())) {
        throw core::FileError(data_->name, "column " + quoted(c.name) + " row " + std::to_string(i) + " holds " +
                                               std::to_string(v) + ", which does not fit int64");
      }
    }
    if constexpr (std::is_integral_v<decltype(v)>) out[i] = static_cast<std::int64_t>(v);
  });
  return out;
}

std::vector<std::string> FeatherTable::strings(const std::string& name) const {
  const FeatherColumn& c = find_column(*data_, name);
  if (!is_string_type(c.type)) wrong_type(*data_, c, "a utf8 column");
  std::vector<std::string> out(static_cast<std::size_t>(c.rows));
  for (std::size_t i = 0; i < out.size(); ++i) {
    if (!c.valid.empty() && c.valid[i] == 0) continue;
    const auto begin = static_cast<std::size_t>(c.offsets[i]);
    out[i].assign(c.chars, begin, static_cast<std::size_t>(c.offsets[i + 1]) - begin);
  }
  return out;
}

FeatherTable parse_feather(const std::uint8_t* data, std::size_t size, const std::string& name) {
  if (data == nullptr && size != 0) throw core::FileError(name, "no bytes to parse (null pointer)");
  try {
    if (size >= kMagicSize && std::memcmp(data, kMagic, kMagicSize) == 0) {
      return FeatherTable(parse_file(data, size, name));
    }
    if (size >= 4 && std::memcmp(data, "FEA1", 4) == 0) {
      throw core::FileError(name, "is a Feather v1 file, which is not supported (rewrite it as Feather v2)");
    }
    if (size >= 4 && load<std::uint32_t>(data) == kContinuation) {
      return FeatherTable(parse_stream(data, size, name));
    }
    if (size == 0) throw core::FileError(name, "is empty, not an Arrow IPC file");
    throw core::FileError(name, "is not an Arrow IPC file or stream (no 'ARROW1' magic, no stream message)");
  } catch (const std::bad_alloc&) {
    throw core::FileError(name, "does not fit in memory while decoding");
  }
}

FeatherTable read_feather(const std::string& path) {
  const detail::FileBuffer bytes = detail::read_file_buffer(path);
  return parse_feather(bytes.data.get(), bytes.size, path);
}

}  // namespace sceneflow::io
