#include "sceneflow/io/cloud_file.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "io_test_support.hpp"
#include "sceneflow/io/arrays.hpp"
#include "sceneflow/io/npz.hpp"
#include "sceneflow/io/scene_flow_npz.hpp"

namespace sceneflow::io {
namespace {

using testing::same_points;
using testing::same_values;

core::PointCloud sample(std::int64_t n) {
  core::PointCloud c;
  c.xyz = testing::random_points(n, 51);
  c.fields["intensity"] = testing::random_values(n, 52, 0, 1);
  c.fields["ring"] = testing::random_channel(n, 53);
  return c;
}

TEST(CloudFile, DispatchesEveryExtensionAndRoundTrips) {
  testing::TempDir dir;
  const core::PointCloud c = sample(50);
  for (const std::string name : {"a.bin", "a.pcd.bin", "a.ply", "a.pcd", "a.npz", "A.PLY"}) {
    SCOPED_TRACE(name);
    write_cloud(dir.file(name), c);
    const core::PointCloud back = read_cloud(dir.file(name));
    EXPECT_TRUE(same_points(back.xyz, c.xyz));
    EXPECT_TRUE(same_values(back.fields.at("intensity"), c.fields.at("intensity")));
    if (name != "a.bin") {
      EXPECT_TRUE(same_values(back.fields.at("ring"), c.fields.at("ring")));
    }
  }
}

TEST(CloudFile, WritesKittiBinForBinAndNuscenesForPcdBin) {
  testing::TempDir dir;
  write_cloud(dir.file("a.bin"), sample(10));
  write_cloud(dir.file("a.pcd.bin"), sample(10));
  EXPECT_EQ(testing::read_bytes(dir.file("a.bin")).size(), 10u * 16);
  EXPECT_EQ(testing::read_bytes(dir.file("a.pcd.bin")).size(), 10u * 20);
}

TEST(CloudFile, NpyHoldsXyzThenFieldsAsColumns) {
  testing::TempDir dir;
  write_cloud(dir.file("a.npy"), sample(20));
  const NpyArray array = read_npy(dir.file("a.npy"));
  EXPECT_EQ(array.shape, (std::vector<std::int64_t>{20, 5}));
  const core::PointCloud back = read_cloud(dir.file("a.npy"));
  EXPECT_TRUE(same_points(back.xyz, sample(20).xyz));
  EXPECT_TRUE(same_values(back.fields.at("column_3"), sample(20).fields.at("intensity")));
  EXPECT_TRUE(same_values(back.fields.at("column_4"), sample(20).fields.at("ring")));
}

TEST(CloudFile, NpyRejectsTooFewColumnsAndIntegerDtype) {
  testing::TempDir dir;
  write_npy(dir.file("a.npy"), NpyArray::from_vector<float>({1, 2, 3, 4}, {2, 2}));
  EXPECT_FILE_ERROR(read_cloud(dir.file("a.npy")), dir.file("a.npy"), "shape [2,2], expected [N,3]");
  write_npy(dir.file("b.npy"), NpyArray::from_vector<std::int32_t>({1, 2, 3}, {1, 3}));
  EXPECT_FILE_ERROR(read_cloud(dir.file("b.npy")), dir.file("b.npy"), "dtype int32");
}

TEST(CloudFile, NpzFallsBackToFrameOneOfAPairFile) {
  testing::TempDir dir;
  core::FramePair pair;
  pair.pos1 = testing::random_points(12, 1);
  pair.pos2 = testing::random_points(13, 2);
  write_kitti_sceneflow(dir.file("p.npz"), pair);
  EXPECT_TRUE(same_points(read_cloud(dir.file("p.npz")).xyz, pair.pos1));
}

TEST(CloudFile, NpzWithoutPointsIsAnError) {
  testing::TempDir dir;
  write_npz(dir.file("x.npz"), {{"other", NpyArray::from_vector<float>({1}, {1})}});
  EXPECT_FILE_ERROR(read_cloud(dir.file("x.npz")), dir.file("x.npz"),
                    "no 'points', 'pos1' or 'points1' array (arrays in file: other)");
}

TEST(CloudFile, UnknownExtensionListsTheSupportedOnes) {
  EXPECT_FILE_ERROR(read_cloud("scan.xyz"), "scan.xyz",
                    "unknown point-cloud file extension (supported: .bin, .pcd.bin, .ply, .pcd, .npy, .npz, each also zstd-compressed");
  EXPECT_FILE_ERROR(write_cloud("scan", sample(1)), "scan", "unknown point-cloud file extension");
}

TEST(CloudFile, RejectsNonFiniteNpzPointsUnlessDropping) {
  testing::TempDir dir;
  core::PointCloud c = sample(4);
  c.xyz(1, 2) = std::nanf("");
  write_cloud(dir.file("a.npz"), c);
  EXPECT_FILE_ERROR(read_cloud(dir.file("a.npz")), dir.file("a.npz"), "non-finite value at row 1");
  ReadOptions drop;
  drop.drop_non_finite = true;
  const core::PointCloud back = read_cloud(dir.file("a.npz"), drop);
  EXPECT_EQ(back.size(), 3);
  EXPECT_EQ(back.fields.at("ring").size(), 3u);
}

TEST(CloudFile, HasCloudExtension) {
  EXPECT_TRUE(has_cloud_extension("x/0001.bin"));
  EXPECT_TRUE(has_cloud_extension("x/n.PCD.BIN"));
  EXPECT_FALSE(has_cloud_extension("x/0001.txt"));
  EXPECT_FALSE(has_cloud_extension("x/0001.bin.tmp.123"));
}

}  // namespace
}  // namespace sceneflow::io
