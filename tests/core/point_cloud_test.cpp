#include "sceneflow/core/point_cloud.hpp"

#include <gtest/gtest.h>

namespace sceneflow::core {
namespace {

TEST(SelectPoints, KeepsFieldsAlignedWithPositions) {
  PointCloud cloud;
  cloud.xyz.resize(3, 3);
  cloud.xyz << 0, 0, 0, 1, 1, 1, 2, 2, 2;
  cloud.fields["intensity"] = {0.f, 10.f, 20.f};
  const PointCloud out = select_points(cloud, {2, 0, 2});
  ASSERT_EQ(out.size(), 3);
  EXPECT_EQ(out.xyz(0, 0), 2.f);
  EXPECT_EQ(out.xyz(1, 1), 0.f);
  EXPECT_EQ(out.fields.at("intensity"), (std::vector<float>{20.f, 0.f, 20.f}));
}

TEST(SelectPoints, PairSelectsFrameOneExtrasWithFrameOneIndices) {
  FramePair pair;
  pair.pos1 = Points::Zero(3, 3);
  pair.pos1.col(0) << 0, 1, 2;
  pair.pos2 = Points::Zero(2, 3);
  pair.pos2.col(0) << 5, 6;
  pair.flow = Points::Zero(3, 3);
  pair.flow->col(1) << 10, 11, 12;
  pair.labels["ground"] = {1, 0, 1};
  const FramePair out = select_points(pair, {1, 2}, {1});
  EXPECT_EQ(out.pos1.rows(), 2);
  EXPECT_EQ(out.pos2.rows(), 1);
  EXPECT_EQ(out.pos2(0, 0), 6.f);
  EXPECT_EQ((*out.flow)(0, 1), 11.f);
  EXPECT_EQ(out.labels.at("ground"), (std::vector<std::int32_t>{0, 1}));
}

}  // namespace
}  // namespace sceneflow::core
