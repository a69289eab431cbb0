#include "sceneflow/io/av2_flow_export.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "io_test_support.hpp"
#include "sceneflow/io/pair_file.hpp"

namespace sceneflow::io {
namespace {

constexpr float kNan = std::numeric_limits<float>::quiet_NaN();

// An export of M = 6 rows: pc1 holds 4 points and 2 NaN rows, pc2 holds 5; rows 0, 2 and 3 of pc1 are valid.
struct Export {
  std::vector<float> pc1 = {1, 0, 0, 2, 0, 0, kNan, kNan, kNan, 3, 0, 0, 4, 0, 0, kNan, kNan, kNan};
  std::vector<float> pc2 = {1, 1, 0, 2, 1, 0, 3, 1, 0, 4, 1, 0, 5, 1, 0, kNan, kNan, kNan};
  std::vector<float> flow = {0.1f, 0, 0, kNan, kNan, kNan, kNan, kNan, kNan, 0.3f, 0, 0, 0.4f, 0, 0, kNan, kNan, kNan};
  std::vector<std::int64_t> valid = {0, 3, 4};
  std::vector<std::int32_t> classes1 = {18, -1, -1, 16, -1, -1};
  std::vector<std::int32_t> classes2 = {18, -1, -1, 16, -1, -1};
  std::vector<bool> ground1 = {false, true, false, false, false, false};
  std::vector<bool> ground2 = {false, false, true, false, false, false};
  std::vector<float> estimate = {0.11f, 0, 0, 0.29f, 0, 0, 0.0f, 0, 0};

  NpzArchive archive() const {
    NpzArchive a;
    a["pc1"] = NpyArray::from_vector(pc1, {6, 3});
    a["pc2"] = NpyArray::from_vector(pc2, {6, 3});
    a["gt_flow_0_1"] = NpyArray::from_vector(flow, {6, 3});
    a["pc1_flows_valid_idx"] = NpyArray::from_vector(valid, {static_cast<std::int64_t>(valid.size())});
    a["pc2_flows_valid_idx"] = NpyArray::from_vector(std::vector<std::int64_t>{0, 1}, {2});
    a["pc1_classes"] = NpyArray::from_vector(classes1, {6});
    a["pc2_classes"] = NpyArray::from_vector(classes2, {6});
    a["ground1"] = NpyArray::from_vector(ground1, {6});
    a["ground2"] = NpyArray::from_vector(ground2, {6});
    a["est_flow"] = NpyArray::from_vector(estimate, {static_cast<std::int64_t>(estimate.size()) / 3, 3});
    return a;
  }
};

TEST(Av2FlowExport, ReadsAsAPairFileWithLabelsAndTheStoredEstimate) {
  testing::TempDir dir;
  write_npz(dir.file("pair.npz"), Export{}.archive());
  const core::FramePair p = read_pair(dir.file("pair.npz"));
  ASSERT_EQ(p.pos1.rows(), 4);
  ASSERT_EQ(p.pos2.rows(), 5);
  EXPECT_FLOAT_EQ(p.pos1(2, 0), 3.f);  // the NaN row is gone
  ASSERT_TRUE(p.flow);
  EXPECT_FLOAT_EQ((*p.flow)(0, 0), 0.1f);
  EXPECT_FLOAT_EQ((*p.flow)(1, 0), 0.f);  // not valid: its NaN flow becomes zero, and it is not scored
  EXPECT_FLOAT_EQ((*p.flow)(3, 0), 0.4f);
  EXPECT_EQ(p.labels.at("valid"), (std::vector<std::int32_t>{1, 0, 1, 1}));
  EXPECT_EQ(p.labels.at("ground"), (std::vector<std::int32_t>{0, 1, 0, 0}));
  EXPECT_EQ(p.labels.at("av2_category"), (std::vector<std::int32_t>{18, -1, 16, -1}));
  EXPECT_EQ(p.labels.at("foreground"), (std::vector<std::int32_t>{1, 0, 1, 0}));
  EXPECT_EQ(p.labels2.at("ground"), (std::vector<std::int32_t>{0, 0, 1, 0, 0}));
  ASSERT_TRUE(p.ego_motion);
  EXPECT_TRUE(p.ego_motion->isIdentity());
  ASSERT_TRUE(p.dt);
  EXPECT_DOUBLE_EQ(*p.dt, 0.1);
  const core::Points& e = p.estimates.at("est_flow");
  EXPECT_FLOAT_EQ(e(0, 0), 0.11f);
  EXPECT_TRUE(std::isnan(e(1, 0)));
  EXPECT_FLOAT_EQ(e(2, 0), 0.29f);
  EXPECT_FLOAT_EQ(e(3, 0), 0.f);
}

TEST(Av2FlowExport, FloatClassesWithNanPaddingAreRead) {
  Export e;
  NpzArchive a = e.archive();
  const float n = kNan;
  a["pc1_classes"] = NpyArray::from_vector(std::vector<float>{18, -1, n, 16, -1, n}, {6});
  a["ground1"] = NpyArray::from_vector(std::vector<float>{0, 1, n, 0, 0, n}, {6});
  const core::FramePair p = av2_flow_export_from_npz(a, "x.npz");
  EXPECT_EQ(p.labels.at("av2_category"), (std::vector<std::int32_t>{18, -1, 16, -1}));
  EXPECT_EQ(p.labels.at("ground"), (std::vector<std::int32_t>{0, 1, 0, 0}));
  a["pc1_classes"] = NpyArray::from_vector(std::vector<float>{18.5f, -1, n, 16, -1, n}, {6});
  EXPECT_FILE_ERROR(av2_flow_export_from_npz(a, "x.npz"), "x.npz", "expected a whole number");
}

TEST(Av2FlowExport, TheEstimateIsOptional) {
  NpzArchive a = Export{}.archive();
  a.erase("est_flow");
  EXPECT_TRUE(av2_flow_export_from_npz(a, "x.npz").estimates.empty());
}

TEST(Av2FlowExport, MalformedExportsAreOneLineErrors) {
  {
    Export e;
    e.valid = {0, 7};
    EXPECT_FILE_ERROR(av2_flow_export_from_npz(e.archive(), "x.npz"), "x.npz", "outside pc1's 6 rows");
  }
  {
    Export e;
    e.valid = {0, 2};  // row 2 is padding
    e.estimate.resize(6);
    EXPECT_FILE_ERROR(av2_flow_export_from_npz(e.archive(), "x.npz"), "x.npz", "not a finite point");
  }
  {
    Export e;
    e.flow[9] = kNan;  // a valid row without its flow
    EXPECT_FILE_ERROR(av2_flow_export_from_npz(e.archive(), "x.npz"), "x.npz", "gt_flow_0_1");
  }
  {
    Export e;
    e.estimate.resize(6);
    EXPECT_FILE_ERROR(av2_flow_export_from_npz(e.archive(), "x.npz"), "x.npz", "'est_flow' has 2 rows");
  }
  {
    Export e;
    e.pc1[1] = kNan;  // a row only partly NaN is damage, not padding
    EXPECT_FILE_ERROR(av2_flow_export_from_npz(e.archive(), "x.npz"), "x.npz", "non-finite");
  }
  {
    NpzArchive a = Export{}.archive();
    a.erase("ground1");
    EXPECT_FILE_ERROR(av2_flow_export_from_npz(a, "x.npz"), "x.npz", "without array 'ground1'");
  }
  {
    NpzArchive a = Export{}.archive();
    a["pc1_classes"] = NpyArray::from_vector(std::vector<std::int32_t>{1, 2}, {2});
    EXPECT_FILE_ERROR(av2_flow_export_from_npz(a, "x.npz"), "x.npz", "'pc1_classes' has shape [2]");
  }
  {
    Export e;
    e.pc1.assign(18, kNan);
    EXPECT_FILE_ERROR(av2_flow_export_from_npz(e.archive(), "x.npz"), "x.npz", "no finite point");
  }
}

}  // namespace
}  // namespace sceneflow::io
