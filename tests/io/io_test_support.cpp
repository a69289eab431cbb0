#include "io_test_support.hpp"

#include <unistd.h>
#include <zlib.h>

#include <atomic>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <stdexcept>

namespace sceneflow::io::testing {

namespace fs = std::filesystem;

TempDir::TempDir() {
  static std::atomic<int> counter{0};
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name = info != nullptr ? std::string(info->test_suite_name()) + "." + info->name() : "io";
  for (char& c : name) {
    if (c == '/') c = '_';
  }
  path_ = ::testing::TempDir() + "sceneflow_io_" + name + "_" + std::to_string(::getpid()) + "_" +
          std::to_string(counter++);
  fs::remove_all(path_);
  fs::create_directories(path_);
}

TempDir::~TempDir() {
  std::error_code ec;
  fs::remove_all(path_, ec);
}

std::string TempDir::file(const std::string& name) const { return path_ + "/" + name; }

core::Points random_points(std::int64_t n, std::uint32_t seed, float scale) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> dist(-scale, scale);
  core::Points p(n, 3);
  for (Eigen::Index i = 0; i < p.rows(); ++i) {
    for (int k = 0; k < 3; ++k) p(i, k) = dist(rng);
  }
  return p;
}

std::vector<float> random_values(std::int64_t n, std::uint32_t seed, float lo, float hi) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> dist(lo, hi);
  std::vector<float> v(static_cast<std::size_t>(n));
  for (float& x : v) x = dist(rng);
  return v;
}

std::vector<std::int32_t> random_labels(std::int64_t n, std::uint32_t seed, std::int32_t lo, std::int32_t hi) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<std::int32_t> dist(lo, hi);
  std::vector<std::int32_t> v(static_cast<std::size_t>(n));
  for (auto& x : v) x = dist(rng);
  return v;
}

std::vector<float> random_channel(std::int64_t n, std::uint32_t seed) {
  std::vector<float> v;
  for (std::int32_t x : random_labels(n, seed, 0, 255)) v.push_back(static_cast<float>(x));
  return v;
}

void write_bytes(const std::string& path, const std::vector<std::uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  if (!out) throw std::runtime_error("test setup: cannot write " + path);
}

void write_text(const std::string& path, const std::string& text) { write_bytes(path, to_bytes(text)); }

std::vector<std::uint8_t> to_bytes(const std::string& text) { return {text.begin(), text.end()}; }

std::vector<std::uint8_t> read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::vector<std::uint8_t> npy_bytes(const std::string& header, const std::vector<std::uint8_t>& data, int major) {
  const std::size_t prefix = major == 1 ? 10 : 12;
  std::string text = header;
  while ((prefix + text.size() + 1) % 64 != 0) text += ' ';
  text += '\n';
  std::vector<std::uint8_t> out = {0x93, 'N', 'U', 'M', 'P', 'Y', static_cast<std::uint8_t>(major), 0};
  const std::size_t length = text.size();
  for (std::size_t i = 0; i < prefix - 8; ++i) out.push_back(static_cast<std::uint8_t>(length >> (8 * i)));
  out.insert(out.end(), text.begin(), text.end());
  out.insert(out.end(), data.begin(), data.end());
  return out;
}

namespace {

void put16(std::vector<std::uint8_t>& out, std::uint32_t v) {
  out.push_back(static_cast<std::uint8_t>(v));
  out.push_back(static_cast<std::uint8_t>(v >> 8));
}
void put32(std::vector<std::uint8_t>& out, std::uint32_t v) {
  put16(out, v & 0xffff);
  put16(out, v >> 16);
}
void put64(std::vector<std::uint8_t>& out, std::uint64_t v) {
  put32(out, static_cast<std::uint32_t>(v));
  put32(out, static_cast<std::uint32_t>(v >> 32));
}

std::vector<std::uint8_t> raw_deflate(const std::vector<std::uint8_t>& data) {
  z_stream zs;
  std::memset(&zs, 0, sizeof zs);
  if (deflateInit2(&zs, 6, Z_DEFLATED, -15, 8, Z_DEFAULT_STRATEGY) != Z_OK) throw std::runtime_error("deflateInit2");
  std::vector<std::uint8_t> out(deflateBound(&zs, static_cast<uLong>(data.size())));
  zs.next_in = const_cast<Bytef*>(data.data());
  zs.avail_in = static_cast<uInt>(data.size());
  zs.next_out = out.data();
  zs.avail_out = static_cast<uInt>(out.size());
  if (deflate(&zs, Z_FINISH) != Z_STREAM_END) throw std::runtime_error("deflate");
  out.resize(zs.total_out);
  deflateEnd(&zs);
  return out;
}

}  // namespace

std::vector<std::uint8_t> zip_bytes(const std::vector<ZipMember>& members) {
  std::vector<std::uint8_t> out;
  std::vector<std::uint8_t> central;
  constexpr std::uint32_t kDosTime = 0, kDosDate = (40u << 9) | (1u << 5) | 1u;  // 2020-01-01
  for (const ZipMember& m : members) {
    const std::uint32_t crc = static_cast<std::uint32_t>(
        crc32(crc32(0, nullptr, 0), m.data.data(), static_cast<uInt>(m.data.size())));
    const std::vector<std::uint8_t> stored = m.deflate ? raw_deflate(m.data) : m.data;
    const std::uint32_t method = m.deflate ? 8 : 0;
    const auto offset = static_cast<std::uint32_t>(out.size());
    put32(out, 0x04034b50);
    put16(out, m.zip64_local ? 45 : 20);
    put16(out, 0);
    put16(out, method);
    put16(out, kDosTime);
    put16(out, kDosDate);
    put32(out, crc);
    put32(out, m.zip64_local ? 0xffffffffu : static_cast<std::uint32_t>(stored.size()));
    put32(out, m.zip64_local ? 0xffffffffu : static_cast<std::uint32_t>(m.data.size()));
    put16(out, static_cast<std::uint32_t>(m.name.size()));
    put16(out, m.zip64_local ? 20 : 0);
    out.insert(out.end(), m.name.begin(), m.name.end());
    if (m.zip64_local) {
      put16(out, 1);
      put16(out, 16);
      put64(out, m.data.size());
      put64(out, stored.size());
    }
    out.insert(out.end(), stored.begin(), stored.end());

    put32(central, 0x02014b50);
    put16(central, m.zip64_local ? 45 : 20);
    put16(central, m.zip64_local ? 45 : 20);
    put16(central, 0);
    put16(central, method);
    put16(central, kDosTime);
    put16(central, kDosDate);
    put32(central, crc);
    put32(central, static_cast<std::uint32_t>(stored.size()));
    put32(central, static_cast<std::uint32_t>(m.data.size()));
    put16(central, static_cast<std::uint32_t>(m.name.size()));
    put16(central, 0);
    put16(central, 0);
    put16(central, 0);
    put16(central, 0);
    put32(central, 0);
    put32(central, offset);
    central.insert(central.end(), m.name.begin(), m.name.end());
  }
  const auto central_offset = static_cast<std::uint32_t>(out.size());
  out.insert(out.end(), central.begin(), central.end());
  put32(out, 0x06054b50);
  put16(out, 0);
  put16(out, 0);
  put16(out, static_cast<std::uint32_t>(members.size()));
  put16(out, static_cast<std::uint32_t>(members.size()));
  put32(out, static_cast<std::uint32_t>(central.size()));
  put32(out, central_offset);
  put16(out, 0);
  return out;
}

std::vector<int> zip_methods(const std::vector<std::uint8_t>& zip) {
  auto get16 = [&](std::size_t at) { return zip[at] | (zip[at + 1] << 8); };
  auto get32 = [&](std::size_t at) {
    return static_cast<std::uint32_t>(get16(at)) | (static_cast<std::uint32_t>(get16(at + 2)) << 16);
  };
  // Walk the central directory (sizes in local headers may be deferred).
  std::size_t eocd = zip.size() - 22;
  while (eocd > 0 && get32(eocd) != 0x06054b50) --eocd;
  const std::uint32_t entries = get16(eocd + 10);
  std::size_t at = get32(eocd + 16);
  std::vector<int> methods;
  for (std::uint32_t e = 0; e < entries; ++e) {
    const std::uint32_t local = get32(at + 42);
    methods.push_back(get16(local + 8));
    at += 46 + get16(at + 28) + get16(at + 30) + get16(at + 32);
  }
  return methods;
}

namespace {
bool same_float(float a, float b) { return (std::isnan(a) && std::isnan(b)) || a == b; }
}  // namespace

::testing::AssertionResult same_points(const core::Points& a, const core::Points& b) {
  if (a.rows() != b.rows()) {
    return ::testing::AssertionFailure() << "rows differ: " << a.rows() << " vs " << b.rows();
  }
  for (Eigen::Index i = 0; i < a.rows(); ++i) {
    for (int k = 0; k < 3; ++k) {
      if (!same_float(a(i, k), b(i, k))) {
        return ::testing::AssertionFailure() << "row " << i << " col " << k << ": " << a(i, k) << " vs " << b(i, k);
      }
    }
  }
  return ::testing::AssertionSuccess();
}

::testing::AssertionResult same_values(const std::vector<float>& a, const std::vector<float>& b) {
  if (a.size() != b.size()) return ::testing::AssertionFailure() << "sizes differ: " << a.size() << " vs " << b.size();
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (!same_float(a[i], b[i])) return ::testing::AssertionFailure() << "index " << i << ": " << a[i] << " vs " << b[i];
  }
  return ::testing::AssertionSuccess();
}

}  // namespace sceneflow::io::testing
