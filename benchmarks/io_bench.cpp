// Reading speed of the io module on 120,000-point inputs, against the floors
// set by zlib (raw inflate of the very same deflate streams) and by reading
// the file bytes. Throughput is bytes of decoded array data per second for
// the npz pairs and file bytes per second for the sweep formats.

#include <benchmark/benchmark.h>
#include <unistd.h>
#include <zlib.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <random>
#include <stdexcept>

#include "sceneflow/io/atomic_file.hpp"
#include "sceneflow/io/npz.hpp"
#include "sceneflow/io/pcd.hpp"
#include "sceneflow/io/ply.hpp"
#include "sceneflow/io/raw_sweeps.hpp"
#include "sceneflow/io/scene_flow_npz.hpp"

namespace {

namespace fs = std::filesystem;
namespace io = sceneflow::io;
namespace core = sceneflow::core;

constexpr std::int64_t kPoints = 120000;

core::Points lidar_like_points(std::uint32_t seed) {
  // Range-image-like structure (rings, smooth azimuth) so deflate sees data
  // as compressible as a real sweep, not white noise.
  std::mt19937 rng(seed);
  std::normal_distribution<float> noise(0.0f, 0.02f);
  core::Points p(kPoints, 3);
  for (std::int64_t i = 0; i < kPoints; ++i) {
    const float azimuth = 6.2831853f * static_cast<float>(i % 2000) / 2000.0f;
    const float ring = static_cast<float>(i / 2000);
    const float range = 5.0f + 0.8f * ring + noise(rng);
    p(i, 0) = range * std::cos(azimuth);
    p(i, 1) = range * std::sin(azimuth);
    p(i, 2) = -1.7f + 0.03f * ring + noise(rng);
  }
  return p;
}

struct Inputs {
  std::string dir;
  std::string deflated, stored, bin, ply, pcd;
  std::size_t decoded_bytes = 0;  // pos1 + pos2 + gt as float32
  std::vector<std::vector<std::uint8_t>> streams;  // raw deflate members of `deflated`
  std::vector<std::size_t> stream_sizes;           // their inflated sizes

  Inputs() {
    dir = (fs::temp_directory_path() / ("sceneflow_io_bench_" + std::to_string(::getpid()))).string();
    fs::create_directories(dir);
    core::FramePair pair;
    pair.pos1 = lidar_like_points(1);
    pair.pos2 = lidar_like_points(2);
    pair.flow = core::Points(pair.pos1.rows(), 3);
    for (std::int64_t i = 0; i < kPoints; ++i) (*pair.flow).row(i) << 0.9f, 0.01f * std::sin(0.001f * i), 0.0f;
    decoded_bytes = 3 * static_cast<std::size_t>(kPoints) * 3 * sizeof(float);
    deflated = dir + "/pair_deflated.npz";
    stored = dir + "/pair_stored.npz";
    io::write_kitti_sceneflow(deflated, pair);
    io::write_npz(stored, io::kitti_sceneflow_to_npz(pair, stored), false);
    core::PointCloud cloud;
    cloud.xyz = pair.pos1;
    cloud.fields["intensity"].assign(kPoints, 0.5f);
    bin = dir + "/sweep.bin";
    ply = dir + "/sweep.ply";
    pcd = dir + "/sweep.pcd";
    io::write_kitti_bin(bin, cloud);
    io::write_ply(ply, cloud);
    io::write_pcd(pcd, cloud);
    extract_streams(io::read_file_bytes(deflated));
  }
  ~Inputs() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }

  /// The raw deflate data of every member, found through the central directory.
  void extract_streams(const std::vector<std::uint8_t>& zip) {
    auto u16 = [&](std::size_t at) { return static_cast<std::size_t>(zip[at] | (zip[at + 1] << 8)); };
    auto u32 = [&](std::size_t at) { return u16(at) | (u16(at + 2) << 16); };
    std::size_t eocd = zip.size() - 22;
    while (u32(eocd) != 0x06054b50) --eocd;
    std::size_t at = u32(eocd + 16);
    for (std::size_t e = 0; e < u16(eocd + 10); ++e) {
      const std::size_t comp = u32(at + 20), size = u32(at + 24), local = u32(at + 42);
      const std::size_t data = local + 30 + u16(local + 26) + u16(local + 28);
      streams.emplace_back(zip.begin() + static_cast<std::ptrdiff_t>(data),
                           zip.begin() + static_cast<std::ptrdiff_t>(data + comp));
      stream_sizes.push_back(size);
      at += 46 + u16(at + 28) + u16(at + 30) + u16(at + 32);
    }
  }
};

const Inputs& inputs() {
  static const Inputs kInputs;
  return kInputs;
}

std::int64_t file_size(const std::string& path) { return static_cast<std::int64_t>(fs::file_size(path)); }

/// The disk floor: one fread of the whole file into a buffer allocated once.
void read_floor(benchmark::State& state, const std::string& path) {
  std::vector<std::uint8_t> buffer(static_cast<std::size_t>(file_size(path)) + 1);
  for (auto _ : state) {
    std::FILE* f = std::fopen(path.c_str(), "rb");
    if (f == nullptr) throw std::runtime_error("cannot open " + path);
    benchmark::DoNotOptimize(std::fread(buffer.data(), 1, buffer.size(), f));
    std::fclose(f);
  }
  state.SetBytesProcessed(state.iterations() * file_size(path));
}

void BM_ReadKittiSceneflowDeflated(benchmark::State& state) {
  const Inputs& in = inputs();
  for (auto _ : state) benchmark::DoNotOptimize(io::read_kitti_sceneflow(in.deflated));
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(in.decoded_bytes));
  state.counters["file_MB"] = static_cast<double>(file_size(in.deflated)) / 1e6;
}
BENCHMARK(BM_ReadKittiSceneflowDeflated)->Unit(benchmark::kMillisecond);

void BM_InflateFloorSameStreams(benchmark::State& state) {
  const Inputs& in = inputs();
  std::vector<std::vector<std::uint8_t>> out(in.streams.size());
  for (std::size_t k = 0; k < out.size(); ++k) out[k].resize(in.stream_sizes[k]);
  for (auto _ : state) {
    for (std::size_t k = 0; k < in.streams.size(); ++k) {
      z_stream zs;
      std::memset(&zs, 0, sizeof zs);
      inflateInit2(&zs, -15);
      zs.next_in = const_cast<Bytef*>(in.streams[k].data());
      zs.avail_in = static_cast<uInt>(in.streams[k].size());
      zs.next_out = out[k].data();
      zs.avail_out = static_cast<uInt>(out[k].size());
      if (inflate(&zs, Z_FINISH) != Z_STREAM_END) throw std::runtime_error("inflate failed");
      inflateEnd(&zs);
      benchmark::DoNotOptimize(out[k].data());
    }
  }
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(in.decoded_bytes));
}
BENCHMARK(BM_InflateFloorSameStreams)->Unit(benchmark::kMillisecond);

void BM_ReadKittiSceneflowStored(benchmark::State& state) {
  const Inputs& in = inputs();
  for (auto _ : state) benchmark::DoNotOptimize(io::read_kitti_sceneflow(in.stored));
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(in.decoded_bytes));
  state.counters["file_MB"] = static_cast<double>(file_size(in.stored)) / 1e6;
}
BENCHMARK(BM_ReadKittiSceneflowStored)->Unit(benchmark::kMillisecond);

void BM_ReadFileFloorStored(benchmark::State& state) {
  const Inputs& in = inputs();
  read_floor(state, in.stored);
}
BENCHMARK(BM_ReadFileFloorStored)->Unit(benchmark::kMillisecond);

void BM_StoredFloorReadAndCrc(benchmark::State& state) {
  // What any zip reader must do for stored members: read the file and check
  // each member's CRC-32 (zlib's crc32, as libzip uses).
  const Inputs& in = inputs();
  std::vector<std::uint8_t> buffer(static_cast<std::size_t>(file_size(in.stored)) + 1);
  for (auto _ : state) {
    std::FILE* f = std::fopen(in.stored.c_str(), "rb");
    if (f == nullptr) throw std::runtime_error("cannot open " + in.stored);
    const std::size_t got = std::fread(buffer.data(), 1, buffer.size(), f);
    std::fclose(f);
    benchmark::DoNotOptimize(crc32(0, buffer.data(), static_cast<uInt>(got)));
  }
  state.SetBytesProcessed(state.iterations() * file_size(in.stored));
}
BENCHMARK(BM_StoredFloorReadAndCrc)->Unit(benchmark::kMillisecond);

void BM_ReadKittiBin(benchmark::State& state) {
  const Inputs& in = inputs();
  for (auto _ : state) benchmark::DoNotOptimize(io::read_kitti_bin(in.bin));
  state.SetBytesProcessed(state.iterations() * file_size(in.bin));
}
BENCHMARK(BM_ReadKittiBin)->Unit(benchmark::kMillisecond);

void BM_ReadFileFloorBin(benchmark::State& state) {
  const Inputs& in = inputs();
  read_floor(state, in.bin);
}
BENCHMARK(BM_ReadFileFloorBin)->Unit(benchmark::kMillisecond);

void BM_ReadPlyBinary(benchmark::State& state) {
  const Inputs& in = inputs();
  for (auto _ : state) benchmark::DoNotOptimize(io::read_ply(in.ply));
  state.SetBytesProcessed(state.iterations() * file_size(in.ply));
}
BENCHMARK(BM_ReadPlyBinary)->Unit(benchmark::kMillisecond);

void BM_ReadPcdBinary(benchmark::State& state) {
  const Inputs& in = inputs();
  for (auto _ : state) benchmark::DoNotOptimize(io::read_pcd(in.pcd));
  state.SetBytesProcessed(state.iterations() * file_size(in.pcd));
}
BENCHMARK(BM_ReadPcdBinary)->Unit(benchmark::kMillisecond);

}  // namespace
