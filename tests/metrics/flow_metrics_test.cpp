#include "sceneflow/metrics/flow_metrics.hpp"

#include <gtest/gtest.h>

#include <array>

#include "sceneflow/core/error.hpp"

namespace sceneflow::metrics {
namespace {

// Hand-computed cases, one point each, truth flow (1, 0, 0) (|d*| = 1 m):
//   error 0.04 m -> r 0.04: ACC(0.05), ACC(0.1), no outlier
//   error 0.07 m -> r 0.07: ACC(0.1) only
//   error 0.2 m  -> r 0.2: outlier (r > 0.1), no accuracy
//   truth (10,0,0), error 0.4 m -> r 0.04: ACC(0.05) by relative error, yet outlier by e > 0.3
core::Points rows(std::initializer_list<std::array<float, 3>> values) {
  core::Points p(static_cast<Eigen::Index>(values.size()), 3);
  Eigen::Index i = 0;
  for (const auto& v : values) p.row(i++) << v[0], v[1], v[2];
  return p;
}

TEST(FlowErrorSums, MatchesHandComputedCases) {
  const core::Points truth = rows({{1, 0, 0}, {1, 0, 0}, {1, 0, 0}, {10, 0, 0}});
  const core::Points predicted = rows({{1.04f, 0, 0}, {1, 0.07f, 0}, {1, 0, 0.2f}, {10.4f, 0, 0}});
  const FlowErrorSums s = flow_error_sums(predicted, truth);
  EXPECT_EQ(s.count, 4);
  EXPECT_NEAR(s.epe(), (0.04 + 0.07 + 0.2 + 0.4) / 4, 1e-6);
  EXPECT_DOUBLE_EQ(s.acc_strict_rate(), 2.0 / 4);
  EXPECT_DOUBLE_EQ(s.acc_relaxed_rate(), 3.0 / 4);
  EXPECT_DOUBLE_EQ(s.outlier_rate(), 2.0 / 4);
}

TEST(FlowErrorSums, ZeroTruthUsesAbsoluteThresholdsOnly) {
  const core::Points truth = rows({{0, 0, 0}, {0, 0, 0}});
  const core::Points predicted = rows({{0.01f, 0, 0}, {0, 0, 0}});
  const FlowErrorSums s = flow_error_sums(predicted, truth);
  EXPECT_DOUBLE_EQ(s.acc_strict_rate(), 1.0);
  EXPECT_DOUBLE_EQ(s.outlier_rate(), 0.5);  // r = 0.01 / 1e-10 is huge
}

TEST(FlowErrorSums, MaskSelectsPointsAndAddAccumulatesPerPoint) {
  const core::Points truth = rows({{1, 0, 0}, {1, 0, 0}, {1, 0, 0}});
  const core::Points predicted = rows({{1, 0, 0}, {2, 0, 0}, {1, 0, 0}});
  const std::vector<std::uint8_t> moving{0, 1, 1};
  FlowErrorSums total = flow_error_sums(predicted, truth, &moving);
  EXPECT_EQ(total.count, 2);
  EXPECT_DOUBLE_EQ(total.epe(), 0.5);
  total.add(flow_error_sums(predicted.topRows(1), truth.topRows(1)));
  EXPECT_EQ(total.count, 3);
  EXPECT_DOUBLE_EQ(total.epe(), 1.0 / 3);
}

TEST(FlowErrorSums, SizeMismatchIsAnError) {
  EXPECT_THROW(flow_error_sums(rows({{0, 0, 0}}), rows({{0, 0, 0}, {1, 1, 1}})), core::Error);
  const std::vector<std::uint8_t> mask{1, 1};
  EXPECT_THROW(flow_error_sums(rows({{0, 0, 0}}), rows({{0, 0, 0}}), &mask), core::Error);
}

TEST(EndPointErrors, AreEuclideanNorms) {
  const auto e = end_point_errors(rows({{3, 4, 0}}), rows({{0, 0, 0}}));
  ASSERT_EQ(e.size(), 1u);
  EXPECT_FLOAT_EQ(e[0], 5.f);
}

TEST(FlowErrorSums, EmptyIsZeroNotNaN) {
  const FlowErrorSums s;
  EXPECT_EQ(s.epe(), 0.0);
  EXPECT_EQ(s.acc_strict_rate(), 0.0);
}

}  // namespace
}  // namespace sceneflow::metrics
