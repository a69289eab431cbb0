#include "sceneflow/losses/nearest_neighbour_loss.hpp"

#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include <limits>

#include "support/error_message.hpp"
#include "support/gradcheck.hpp"
#include "support/synthetic_clouds.hpp"

namespace sceneflow::losses {
namespace {

// Brute-force Eq. 2 on float64 copies.
double reference_nn_loss(const at::Tensor& moved, const at::Tensor& target) {
  const auto a = moved.to(at::kDouble).contiguous();
  const auto b = target.to(at::kDouble).contiguous();
  const auto pa = a.accessor<double, 3>();
  const auto pb = b.accessor<double, 3>();
  double sum = 0;
  for (std::int64_t s = 0; s < a.size(0); ++s) {
    for (std::int64_t i = 0; i < a.size(1); ++i) {
      double best = std::numeric_limits<double>::infinity();
      for (std::int64_t j = 0; j < b.size(1); ++j) {
        double d = 0;
        for (int c = 0; c < 3; ++c) d += (pa[s][i][c] - pb[s][j][c]) * (pa[s][i][c] - pb[s][j][c]);
        best = std::min(best, d);
      }
      sum += best;
    }
  }
  return sum / static_cast<double>(a.size(0) * a.size(1));
}

TEST(NearestNeighbourLoss, IsZeroWhenMovedPointsCoincideWithFrameTwo) {
  // Y holds every moved point (shuffled) plus extra points: each x̂' has itself as nearest neighbour.
  const at::Tensor moved = test::uniform_cloud(2, 40, 11, at::kFloat);
  const at::Tensor extra = test::uniform_cloud(2, 25, 12, at::kFloat);
  const at::Tensor target = at::cat({moved.flip(1), extra}, 1);
  EXPECT_EQ(nearest_neighbour_loss(moved, target).item<float>(), 0.f);
}

TEST(NearestNeighbourLoss, MatchesHandComputedDistances) {
  // Moved (0,0,0) and (5,0,0); Y = {(1,0,0), (4,0,2)}: nearest distances² 1 and 1+4=5 -> mean 3.
  const at::Tensor moved = at::tensor({0.f, 0.f, 0.f, 5.f, 0.f, 0.f}).view({1, 2, 3});
  const at::Tensor target = at::tensor({1.f, 0.f, 0.f, 4.f, 0.f, 2.f}).view({1, 2, 3});
  EXPECT_FLOAT_EQ(nearest_neighbour_loss(moved, target).item<float>(), 3.f);
  const NearestNeighbours nn = nearest_neighbours(moved, target);
  EXPECT_EQ(nn.index[0][0].item<std::int64_t>(), 0);
  EXPECT_EQ(nn.index[0][1].item<std::int64_t>(), 1);
}

TEST(NearestNeighbourLoss, MatchesBruteForceOnRandomClouds) {
  const at::Tensor moved = test::uniform_cloud(3, 70, 21, at::kFloat, 5, 5, 2);
  const at::Tensor target = test::uniform_cloud(3, 90, 22, at::kFloat, 5, 5, 2);
  EXPECT_NEAR(nearest_neighbour_loss(moved, target).item<float>(), reference_nn_loss(moved, target), 1e-5);
}

TEST(NearestNeighbourLoss, GradientFlowsThroughMovedPointsAndMatchesCentralDifferences) {
  const at::Tensor pos1 = test::uniform_cloud(2, 12, 31, at::kDouble, 3, 3, 1);
  const at::Tensor pos2 = test::uniform_cloud(2, 15, 32, at::kDouble, 3, 3, 1);
  const auto result =
      test::numeric_gradcheck([&](const at::Tensor& flow) { return nearest_neighbour_loss(pos1 + flow, pos2); },
                              test::uniform_features(2, 12, 3, 33, at::kDouble) * 0.1);
  EXPECT_LT(result.max_abs_error, 1e-7);
  EXPECT_GT(result.max_abs_grad, 1e-3);
}

TEST(NearestNeighbourLoss, GradientIsTwiceTheOffsetToTheNeighbourOverN) {
  const at::Tensor moved = test::uniform_cloud(1, 8, 41, at::kDouble, 2, 2, 2).set_requires_grad(true);
  const at::Tensor target = test::uniform_cloud(1, 20, 42, at::kDouble, 2, 2, 2).set_requires_grad(true);
  nearest_neighbour_loss(moved, target).backward();
  const at::Tensor expected = 2.0 * (moved - nearest_neighbours(moved, target).points).detach() / 8.0;
  EXPECT_TRUE(at::allclose(moved.grad(), expected, 1e-12, 1e-12));
  // The neighbour search carries no gradient: nothing reaches frame 2.
  EXPECT_FALSE(target.grad().defined() && target.grad().abs().sum().item<double>() != 0.0);
}

TEST(NearestNeighbourLoss, RejectsAnEmptyTargetAndMismatchedBatches) {
  const std::string empty = test::error_message([] {
    nearest_neighbour_loss(at::zeros({1, 4, 3}), at::zeros({1, 0, 3}));
  });
  EXPECT_NE(empty.find("target: no points"), std::string::npos) << empty;
  const std::string batch = test::error_message([] {
    nearest_neighbour_loss(at::zeros({2, 4, 3}), at::zeros({1, 4, 3}));
  });
  EXPECT_NE(batch.find("target: expected batch size 2"), std::string::npos) << batch;
}

}  // namespace
}  // namespace sceneflow::losses
