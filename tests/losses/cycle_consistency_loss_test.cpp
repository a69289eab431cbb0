#include "sceneflow/losses/cycle_consistency_loss.hpp"

#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "sceneflow/core/error.hpp"
#include "sceneflow/losses/nearest_neighbour_loss.hpp"
#include "sceneflow/losses/self_supervised_loss.hpp"
#include "support/error_message.hpp"
#include "support/gradcheck.hpp"
#include "support/synthetic_clouds.hpp"

namespace sceneflow::losses {
namespace {

at::Tensor zero_flow(const at::Tensor& from, const at::Tensor&) { return at::zeros_like(from); }

// The flow that moves the centroid of `from` onto the centroid of `to`: exact for a translated cloud.
at::Tensor centroid_flow(const at::Tensor& from, const at::Tensor& to) {
  return (to.mean(1, true) - from.mean(1, true)).expand_as(from);
}

TEST(AnchorPoints, AreTheConvexCombinationOfMovedPointsAndNeighbours) {
  const at::Tensor moved = at::tensor({0.f, 0.f, 0.f, 2.f, 2.f, 2.f}).view({1, 2, 3});
  const at::Tensor nn = at::tensor({4.f, 0.f, 0.f, 2.f, 2.f, 6.f}).view({1, 2, 3});
  const at::Tensor expected = at::tensor({1.f, 0.f, 0.f, 2.f, 2.f, 3.f}).view({1, 2, 3});
  EXPECT_TRUE(at::equal(anchor_points(moved, nn, 0.75), expected));
  EXPECT_TRUE(at::equal(anchor_points(moved, nn, 1.0), moved));
  EXPECT_TRUE(at::equal(anchor_points(moved, nn, 0.0), nn));
  const std::string message = test::error_message([&] { anchor_points(moved, nn, 1.5); });
  EXPECT_NE(message.find("lambda: expected a value in [0,1]"), std::string::npos) << message;
}

TEST(CycleConsistencyLoss, IsTheMeanSquaredDistanceBackToTheOrigin) {
  // start + reverse: (1,0,0) and (0,0,2); origin zeros -> (1 + 4) / 2.
  const at::Tensor start = at::tensor({1.f, 1.f, 0.f, 0.f, 0.f, 0.f}).view({1, 2, 3});
  const at::Tensor reverse = at::tensor({0.f, -1.f, 0.f, 0.f, 0.f, 2.f}).view({1, 2, 3});
  EXPECT_FLOAT_EQ(cycle_consistency_loss(start, reverse, at::zeros({1, 2, 3})).item<float>(), 2.5f);
}

TEST(CycleConsistencyLoss, GradientMatchesCentralDifferences) {
  const at::Tensor origin = test::uniform_cloud(2, 6, 51, at::kDouble, 2, 2, 2);
  const at::Tensor reverse = test::uniform_features(2, 6, 3, 52, at::kDouble);
  const auto result =
      test::numeric_gradcheck([&](const at::Tensor& s) { return cycle_consistency_loss(s, reverse, origin); },
                              test::uniform_cloud(2, 6, 53, at::kDouble, 2, 2, 2));
  EXPECT_LT(result.max_abs_error, 1e-8);
  EXPECT_GT(result.max_abs_grad, 1e-3);
}

TEST(SelfSupervisedLoss, ZeroFlowHasNonZeroAnchoredCycleLossButZeroPlainCycleLoss) {
  // The paper's argument for anchoring: d̂ = 0 is a minimum of the plain cycle loss (x̂'' = x exactly) but
  // not of the anchored one, whose start 0.5 x + 0.5 NN(x) is off x by half the nearest-neighbour offset.
  const at::Tensor pos1 = test::uniform_cloud(2, 50, 61, at::kDouble, 4, 4, 1);
  const at::Tensor pos2 = test::uniform_cloud(2, 60, 62, at::kDouble, 4, 4, 1) + 0.3;
  SelfSupervisedLossOptions plain;
  plain.lambda = 1.0;
  const SelfSupervisedLoss p = self_supervised_loss(zero_flow, pos1, pos2, plain);
  EXPECT_EQ(p.cycle.item<double>(), 0.0);

  const SelfSupervisedLoss anchored = self_supervised_loss(zero_flow, pos1, pos2);
  const double nn = nearest_neighbour_loss(pos1, pos2).item<double>();
  EXPECT_GT(nn, 0.01);
  EXPECT_NEAR(anchored.cycle.item<double>(), 0.25 * nn, 1e-12);
  EXPECT_NEAR(anchored.nn.item<double>(), nn, 1e-12);
  EXPECT_NEAR(anchored.total.item<double>(), 1.25 * nn, 1e-12);
}

TEST(SelfSupervisedLoss, VanishesForTheTrueFlowOfATranslatedCloud) {
  const at::Tensor pos1 = test::uniform_cloud(1, 40, 71, at::kDouble, 4, 4, 1);
  const at::Tensor pos2 = (pos1 + at::tensor({0.5, -0.25, 0.1}, at::kDouble)).flip(1);
  const SelfSupervisedLoss loss = self_supervised_loss(centroid_flow, pos1, pos2);
  EXPECT_NEAR(loss.nn.item<double>(), 0.0, 1e-20);
  EXPECT_NEAR(loss.cycle.item<double>(), 0.0, 1e-20);
}

TEST(SelfSupervisedLoss, ReversePassStartsFromTheAnchorsAndFlowsOntoFrameOne) {
  const at::Tensor pos1 = test::uniform_cloud(1, 10, 81, at::kFloat, 2, 2, 1);
  const at::Tensor pos2 = test::uniform_cloud(1, 12, 82, at::kFloat, 2, 2, 1);
  std::vector<std::pair<at::Tensor, at::Tensor>> calls;
  const auto recording = [&](const at::Tensor& from, const at::Tensor& to) {
    calls.emplace_back(from.detach().clone(), to.detach().clone());
    return at::full_like(from, 0.1);
  };
  SelfSupervisedLossOptions options;
  options.lambda = 0.25;
  self_supervised_loss(recording, pos1, pos2, options);
  ASSERT_EQ(calls.size(), 2u);
  EXPECT_TRUE(at::equal(calls[0].first, pos1));
  EXPECT_TRUE(at::equal(calls[0].second, pos2));
  const at::Tensor moved = pos1 + 0.1;
  const at::Tensor expected_start = 0.25 * moved + 0.75 * nearest_neighbours(moved, pos2).points;
  EXPECT_TRUE(at::allclose(calls[1].first, expected_start, 1e-6, 1e-6));
  EXPECT_TRUE(at::equal(calls[1].second, pos1));
}

TEST(SelfSupervisedLoss, WeightsSwitchTermsOffAndSkipTheReversePass) {
  const at::Tensor pos1 = test::uniform_cloud(1, 10, 91, at::kFloat, 2, 2, 1);
  const at::Tensor pos2 = test::uniform_cloud(1, 12, 92, at::kFloat, 2, 2, 1);
  int calls = 0;
  const auto counting = [&](const at::Tensor& from, const at::Tensor&) {
    ++calls;
    return at::full_like(from, 0.2);
  };
  SelfSupervisedLossOptions nn_only;
  nn_only.w_cycle = 0;
  const SelfSupervisedLoss a = self_supervised_loss(counting, pos1, pos2, nn_only);
  EXPECT_EQ(calls, 1);
  EXPECT_FALSE(a.cycle.defined());
  EXPECT_EQ(a.total.item<float>(), a.nn.item<float>());

  calls = 0;
  SelfSupervisedLossOptions cycle_only;
  cycle_only.w_nn = 0;
  cycle_only.w_cycle = 2;
  const SelfSupervisedLoss b = self_supervised_loss(counting, pos1, pos2, cycle_only);
  EXPECT_EQ(calls, 2);
  EXPECT_FALSE(b.nn.defined());
  EXPECT_FLOAT_EQ(b.total.item<float>(), 2 * b.cycle.item<float>());

  nn_only.evaluate_all_terms = true;
  const SelfSupervisedLoss c = self_supervised_loss(counting, pos1, pos2, nn_only);
  ASSERT_TRUE(c.cycle.defined());
  EXPECT_EQ(c.total.item<float>(), c.nn.item<float>());
}

// g_W(P, Q) = P W + (mean Q - mean P) v: a differentiable stand-in for the network, so that the numeric
// check covers the forward pass, the anchors built from it and the reverse pass together.
at::Tensor linear_flow(const at::Tensor& w, const at::Tensor& from, const at::Tensor& to) {
  const at::Tensor v = w.narrow(0, 3, 1);
  return at::matmul(from, w.narrow(0, 0, 3)) + (to.mean(1, true) - from.mean(1, true)) * v;
}

void expect_gradient_matches(const SelfSupervisedLossOptions& options) {
  const at::Tensor pos1 = test::uniform_cloud(2, 16, 101, at::kDouble, 3, 3, 1);
  const at::Tensor pos2 = test::uniform_cloud(2, 20, 102, at::kDouble, 3, 3, 1) + 0.2;
  const at::Tensor w0 = test::uniform_features(1, 4, 3, 103, at::kDouble).squeeze(0) * 0.2;
  const auto result = test::numeric_gradcheck(
      [&](const at::Tensor& w) {
        const FlowFunction g = [&w](const at::Tensor& from, const at::Tensor& to) { return linear_flow(w, from, to); };
        return self_supervised_loss(g, pos1, pos2, options).total;
      },
      w0);
  EXPECT_LT(result.max_abs_error, 1e-7) << "lambda " << options.lambda;
  EXPECT_GT(result.max_abs_grad, 1e-3);
}

TEST(SelfSupervisedLoss, GradientThroughBothPassesMatchesCentralDifferences) {
  SelfSupervisedLossOptions anchored;
  expect_gradient_matches(anchored);
  SelfSupervisedLossOptions plain;
  plain.lambda = 1.0;
  expect_gradient_matches(plain);
  SelfSupervisedLossOptions cycle_only;
  cycle_only.w_nn = 0;
  cycle_only.lambda = 0.3;
  expect_gradient_matches(cycle_only);
}

TEST(SelfSupervisedLoss, NonFiniteForwardFlowGivesNanTermsInsteadOfAnError) {
  const at::Tensor pos1 = test::uniform_cloud(1, 10, 111, at::kFloat, 2, 2, 1);
  const at::Tensor pos2 = test::uniform_cloud(1, 12, 112, at::kFloat, 2, 2, 1);
  const auto diverged = [](const at::Tensor& from, const at::Tensor&) {
    return at::full_like(from, std::numeric_limits<float>::quiet_NaN());
  };
  const SelfSupervisedLoss loss = self_supervised_loss(diverged, pos1, pos2);
  EXPECT_TRUE(std::isnan(loss.total.item<float>()));
  EXPECT_TRUE(std::isnan(loss.nn.item<float>()));
  EXPECT_TRUE(std::isnan(loss.cycle.item<float>()));
}

TEST(SelfSupervisedLossOptions, RejectBadValuesNamingTheKey) {
  const auto message = [](SelfSupervisedLossOptions o) {
    try {
      o.validate("objective");
    } catch (const core::ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("<no error>");
  };
  SelfSupervisedLossOptions o;
  o.lambda = 1.5;
  EXPECT_EQ(message(o).rfind("objective.lambda: must lie in [0,1]", 0), 0u) << message(o);
  o = {};
  o.w_nn = -1;
  EXPECT_EQ(message(o).rfind("objective.w_nn: must be a finite number >= 0", 0), 0u) << message(o);
  o = {};
  o.w_nn = 0;
  o.w_cycle = 0;
  EXPECT_NE(message(o).find("both 0"), std::string::npos) << message(o);
  o = {};
  o.w_cycle = std::nan("");
  EXPECT_EQ(message(o).rfind("objective.w_cycle:", 0), 0u) << message(o);
}

}  // namespace
}  // namespace sceneflow::losses
