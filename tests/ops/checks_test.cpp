#include "sceneflow/ops/point_ops.hpp"

#include "support/error_message.hpp"

#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include <limits>

namespace sceneflow::ops {
namespace {

using test::error_message;

const auto kCloud = [] { return at::zeros({2, 5, 3}); };

TEST(OpsInputChecks, WrongCoordinateShapeNamesArgumentAndShape) {
  EXPECT_EQ(error_message([] { knn(at::zeros({4, 10}), kCloud(), 1); }), "knn: query must be [B,M,3], got [4,10]");
  EXPECT_EQ(error_message([] { knn(kCloud(), at::zeros({2, 5, 2}), 1); }), "knn: ref must be [B,N,3], got [2,5,2]");
  EXPECT_EQ(error_message([] {
              farthest_point_sample(at::zeros({5, 3}), 2);
            }),
            "farthest_point_sample: xyz must be [B,N,3], got [5,3]");
  EXPECT_EQ(error_message([] {
              ball_query(kCloud(), at::zeros({2, 3}), 1.0, 4);
            }),
            "ball_query: centres must be [B,M,3], got [2,3]");
  EXPECT_EQ(error_message([] {
              three_interpolate(at::zeros({2, 4, 4}), kCloud(), at::zeros({2, 5, 1}));
            }),
            "three_interpolate: targets must be [B,n,3], got [2,4,4]");
}

TEST(OpsInputChecks, WrongDtypeIsNamed) {
  EXPECT_EQ(error_message([] { knn(kCloud().to(at::kLong), kCloud(), 1); }),
            "knn: query must be float32 or float64, got int64");
  EXPECT_EQ(error_message([] { knn(kCloud(), kCloud().to(at::kDouble), 1); }),
            "knn: ref has dtype float64 but query has dtype float32");
  EXPECT_EQ(error_message([] {
              gather_points(kCloud(), at::zeros({2, 3}, at::kInt));
            }),
            "gather_points: idx must be int64, got int32");
  EXPECT_EQ(error_message([] {
              three_interpolate(kCloud(), kCloud(), at::zeros({2, 5, 1}, at::kDouble));
            }),
            "three_interpolate: source_features has dtype float64 but targets has dtype float32");
}

TEST(OpsInputChecks, BatchMismatchIsNamed) {
  EXPECT_EQ(error_message([] {
              group_points(at::zeros({3, 5, 4}), at::zeros({2, 4, 2}, at::kLong));
            }),
            "group_points: idx has batch 2 but features has batch 3");
  EXPECT_EQ(error_message([] {
              knn(kCloud(), at::zeros({3, 5, 3}), 1);
            }),
            "knn: ref has batch 3 but query has batch 2");
  EXPECT_EQ(error_message([] {
              ball_query(kCloud(), at::zeros({1, 2, 3}), 1.0, 2);
            }),
            "ball_query: centres has batch 1 but xyz has batch 2");
}

TEST(OpsInputChecks, WrongIndexShapeIsNamed) {
  EXPECT_EQ(error_message([] {
              group_points(kCloud(), at::zeros({2, 4}, at::kLong));
            }),
            "group_points: idx must be [B,M,K], got [2,4]");
  EXPECT_EQ(error_message([] {
              gather_points(at::zeros({2, 5}), at::zeros({2, 4}, at::kLong));
            }),
            "gather_points: features must be [B,N,C], got [2,5]");
  EXPECT_EQ(error_message([] {
              three_interpolate(kCloud(), kCloud(), at::zeros({2, 4, 1}));
            }),
            "three_interpolate: source_features has 4 points but sources has 5");
}

TEST(OpsInputChecks, OutOfRangeIndicesAreErrors) {
  EXPECT_EQ(error_message([] {
              gather_points(kCloud(), at::full({2, 3}, 5, at::kLong));
            }),
            "gather_points: idx holds index 5 out of range [0,5) for features with 5 points");
  EXPECT_EQ(error_message([] {
              group_points(kCloud(), at::full({2, 1, 2}, -1, at::kLong));
            }),
            "group_points: idx holds index -1 out of range [0,5) for features with 5 points");
  EXPECT_EQ(error_message([] {
              gather_points(at::zeros({1, 0, 2}), at::zeros({1, 1}, at::kLong));
            }),
            "gather_points: idx holds index 0 out of range [0,0) for features with 0 points");
}

TEST(OpsInputChecks, NonFiniteCoordinatesAreErrors) {
  auto bad = kCloud();
  bad[1][2][0] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_EQ(error_message([&] { knn(kCloud(), bad, 1); }).rfind("knn: ref must hold finite coordinates", 0), 0U);
  EXPECT_EQ(error_message([&] {
              farthest_point_sample(bad, 2);
            }).rfind("farthest_point_sample: xyz must hold finite coordinates", 0),
            0U);
  bad[1][2][0] = std::numeric_limits<float>::infinity();
  EXPECT_EQ(error_message([&] { ball_query(bad, kCloud(), 1.0, 2); }).rfind("ball_query: xyz must hold finite", 0), 0U);
  EXPECT_EQ(error_message([&] {
              three_interpolate(bad, kCloud(), at::zeros({2, 5, 1}));
            }).rfind("three_interpolate: targets must hold finite", 0),
            0U);
}

TEST(OpsInputChecks, BadScalarArgumentsAreErrors) {
  EXPECT_EQ(error_message([] { knn(kCloud(), kCloud(), 0); }), "knn: k must be >= 1, got 0");
  EXPECT_EQ(error_message([] { farthest_point_sample(kCloud(), -1); }),
            "farthest_point_sample: m must be >= 0, got -1");
  EXPECT_EQ(error_message([] { ball_query(kCloud(), kCloud(), 0.0, 4); }),
            "ball_query: radius must be finite and > 0, got 0");
  EXPECT_EQ(error_message([] { ball_query(kCloud(), kCloud(), 1.0, 0); }), "ball_query: nsample must be >= 1, got 0");
}

TEST(OpsInputChecks, UndefinedTensorIsNamed) {
  EXPECT_EQ(error_message([] {
              gather_points(at::Tensor(), at::zeros({2, 3}, at::kLong));
            }),
            "gather_points: features is an undefined tensor");
}

}  // namespace
}  // namespace sceneflow::ops
