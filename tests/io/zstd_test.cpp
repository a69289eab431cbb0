// zstd-compressed inputs: every reader inflates "<name>.zst" as it reads it. The reference compressor is
// libzstd's own one-shot and streaming encoder, independent of the reader's streaming decoder.

#include <gtest/gtest.h>
#include <zstd.h>

#include "io_test_support.hpp"
#include "sceneflow/io/atomic_file.hpp"
#include "sceneflow/io/cloud_file.hpp"
#include "sceneflow/io/pair_file.hpp"
#include "sceneflow/io/scene_flow_npz.hpp"
#include "sceneflow/io/sequence.hpp"
#include "sceneflow/io/sweep_log.hpp"

namespace sceneflow::io {
namespace {

using testing::same_points;

std::vector<std::uint8_t> compress(const std::vector<std::uint8_t>& plain) {
  std::vector<std::uint8_t> out(ZSTD_compressBound(plain.size()));
  const std::size_t n = ZSTD_compress(out.data(), out.size(), plain.data(), plain.size(), 3);
  EXPECT_FALSE(ZSTD_isError(n));
  out.resize(n);
  return out;
}

// A frame without its content size in the header, as a streaming writer (zstd reading a pipe) makes it.
std::vector<std::uint8_t> compress_streaming(const std::vector<std::uint8_t>& plain) {
  ZSTD_CCtx* ctx = ZSTD_createCCtx();
  std::vector<std::uint8_t> out(ZSTD_compressBound(plain.size()) + 64);
  ZSTD_inBuffer in{plain.data(), plain.size(), 0};
  ZSTD_outBuffer dst{out.data(), out.size(), 0};
  std::size_t left = 0;
  do {
    left = ZSTD_compressStream2(ctx, &dst, &in, ZSTD_e_end);
    EXPECT_FALSE(ZSTD_isError(left));
  } while (left != 0 && !ZSTD_isError(left));
  ZSTD_freeCCtx(ctx);
  out.resize(dst.pos);
  return out;
}

void compress_file(const std::string& from, const std::string& to) {
  testing::write_bytes(to, compress(testing::read_bytes(from)));
}

core::PointCloud sample(std::int64_t n) {
  core::PointCloud c;
  c.xyz = testing::random_points(n, 61);
  c.fields["intensity"] = testing::random_values(n, 62, 0, 1);
  return c;
}

TEST(Zstd, EveryCloudFormatReadsCompressed) {
  testing::TempDir dir;
  const core::PointCloud c = sample(300);
  for (const std::string name : {"a.bin", "a.pcd.bin", "a.ply", "a.pcd", "a.npy", "a.npz"}) {
    SCOPED_TRACE(name);
    write_cloud(dir.file(name), c);
    compress_file(dir.file(name), dir.file(name + ".zst"));
    EXPECT_TRUE(has_cloud_extension(name + ".zst"));
    EXPECT_TRUE(same_points(read_cloud(dir.file(name + ".zst")).xyz, read_cloud(dir.file(name)).xyz));
  }
  EXPECT_TRUE(has_cloud_extension("B.BIN.ZST"));
  EXPECT_FALSE(has_cloud_extension("a.txt.zst"));
}

TEST(Zstd, PairFilesReadCompressed) {
  testing::TempDir dir;
  core::FramePair pair;
  pair.pos1 = testing::random_points(40, 63);
  pair.pos2 = testing::random_points(50, 64);
  pair.flow = testing::random_points(40, 65, 1.0f);
  write_kitti_sceneflow(dir.file("p.npz"), pair);
  compress_file(dir.file("p.npz"), dir.file("p.npz.zst"));
  const core::FramePair back = read_pair(dir.file("p.npz.zst"));
  EXPECT_TRUE(same_points(back.pos2, pair.pos2));
  EXPECT_TRUE(same_points(*back.flow, *pair.flow));
}

TEST(Zstd, FramesWithoutContentSizeAndConcatenatedFramesInflate) {
  testing::TempDir dir;
  // 3 MiB of KITTI records: past the decoder's first 1 MiB buffer, so it must grow.
  const core::PointCloud c = sample(200000);
  write_cloud(dir.file("big.bin"), c);
  const std::vector<std::uint8_t> plain = testing::read_bytes(dir.file("big.bin"));
  testing::write_bytes(dir.file("s.bin.zst"), compress_streaming(plain));
  EXPECT_TRUE(same_points(read_cloud(dir.file("s.bin.zst")).xyz, c.xyz));

  const std::size_t half = plain.size() / 2;  // a multiple of the 16-byte record
  std::vector<std::uint8_t> two = compress(std::vector<std::uint8_t>(plain.begin(), plain.begin() + half));
  const std::vector<std::uint8_t> second = compress(std::vector<std::uint8_t>(plain.begin() + half, plain.end()));
  two.insert(two.end(), second.begin(), second.end());
  testing::write_bytes(dir.file("two.bin.zst"), two);
  EXPECT_TRUE(same_points(read_cloud(dir.file("two.bin.zst")).xyz, c.xyz));
}

TEST(Zstd, BadDataIsAOneLineErrorNamingTheFile) {
  testing::TempDir dir;
  write_cloud(dir.file("a.bin"), sample(1000));
  const std::vector<std::uint8_t> packed = compress(testing::read_bytes(dir.file("a.bin")));

  testing::write_bytes(dir.file("plain.bin.zst"), testing::read_bytes(dir.file("a.bin")));
  EXPECT_FILE_ERROR(read_cloud(dir.file("plain.bin.zst")), "plain.bin.zst", "not zstd-compressed");

  testing::write_bytes(dir.file("short.bin.zst"), std::vector<std::uint8_t>(packed.begin(), packed.end() - 10));
  EXPECT_FILE_ERROR(read_cloud(dir.file("short.bin.zst")), "short.bin.zst", "truncated");

  std::vector<std::uint8_t> garbage(packed.begin(), packed.begin() + 4);  // the magic number, then noise
  for (int i = 0; i < 64; ++i) garbage.push_back(static_cast<std::uint8_t>(0xA5 ^ (i * 37)));
  testing::write_bytes(dir.file("garbage.bin.zst"), garbage);
  EXPECT_FILE_ERROR(read_cloud(dir.file("garbage.bin.zst")), "garbage.bin.zst", "zstd data");

  testing::write_bytes(dir.file("empty.bin.zst"), {});
  EXPECT_FILE_ERROR(read_cloud(dir.file("empty.bin.zst")), "empty.bin.zst", "not zstd-compressed");

  EXPECT_FILE_ERROR(write_cloud(dir.file("out.bin.zst"), sample(3)), "out.bin.zst", "cannot write zstd");
}

TEST(Zstd, SweepFoldersListCompressedSweepsUnderTheirPlainNames) {
  testing::TempDir dir;
  for (int i = 0; i < 3; ++i) {
    const std::string name = "00000" + std::to_string(i) + ".bin";
    write_cloud(dir.file(name), sample(20 + i));
    compress_file(dir.file(name), dir.file(name + ".zst"));
    std::remove(dir.file(name).c_str());
  }
  const SweepLog log(dir.path(), LogFormat::kSweeps);
  ASSERT_EQ(log.size(), 3);
  EXPECT_EQ(log.sweeps()[1].name, "000001");
  EXPECT_EQ(log.sweep(2).size(), 22);
}

}  // namespace
}  // namespace sceneflow::io
