#include "sceneflow/losses/supervised_loss.hpp"

#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include "support/error_message.hpp"
#include "support/gradcheck.hpp"
#include "support/synthetic_clouds.hpp"

namespace sceneflow::losses {
namespace {

TEST(SupervisedLoss, IsTheMeanSquaredEndPointError) {
  // Two points: errors (1,2,2) and (0,0,3) -> squared norms 9 and 9 -> mean 9; with (0,0,1): (9 + 1) / 2 = 5.
  const at::Tensor predicted = at::tensor({1.f, 2.f, 2.f, 0.f, 0.f, 1.f}).view({1, 2, 3});
  const at::Tensor truth = at::zeros({1, 2, 3});
  EXPECT_FLOAT_EQ(supervised_loss(predicted, truth).item<float>(), 5.f);
}

TEST(SupervisedLoss, AveragesOverEveryPointOfTheBatch) {
  // Batch of two, one point each: squared errors 4 and 16 -> 10.
  const at::Tensor predicted = at::tensor({2.f, 0.f, 0.f, 0.f, 4.f, 0.f}).view({2, 1, 3});
  EXPECT_FLOAT_EQ(supervised_loss(predicted, at::zeros({2, 1, 3})).item<float>(), 10.f);
}

TEST(SupervisedLoss, MaskCountsOnlyTheSelectedPoints) {
  const at::Tensor predicted = at::tensor({1.f, 0.f, 0.f, 3.f, 0.f, 0.f, 0.f, 2.f, 0.f}).view({1, 3, 3});
  const at::Tensor mask = at::tensor({1, 0, 1}, at::kInt).view({1, 3});
  // (1 + 4) / 2; the unmasked 9 is ignored.
  EXPECT_FLOAT_EQ(supervised_loss(predicted, at::zeros({1, 3, 3}), mask).item<float>(), 2.5f);
  EXPECT_FLOAT_EQ(supervised_loss(predicted, at::zeros({1, 3, 3}), at::zeros({1, 3})).item<float>(), 0.f);
}

TEST(SupervisedLoss, GradientMatchesCentralDifferences) {
  const at::Tensor truth = test::uniform_features(2, 5, 3, 3, at::kDouble);
  const at::Tensor mask = at::tensor({1, 1, 0, 1, 1, 0, 1, 1, 1, 1}).view({2, 5});
  const auto result = test::numeric_gradcheck([&](const at::Tensor& p) { return supervised_loss(p, truth, mask); },
                                              test::uniform_features(2, 5, 3, 4, at::kDouble));
  EXPECT_LT(result.max_abs_error, 1e-8);
  EXPECT_GT(result.max_abs_grad, 1e-3);
}

TEST(SupervisedLoss, RejectsMismatchedShapesNamingTheArgument) {
  const std::string message = test::error_message([] { supervised_loss(at::zeros({1, 4, 3}), at::zeros({1, 5, 3})); });
  EXPECT_NE(message.find("truth: expected the shape of predicted"), std::string::npos) << message;
  const std::string bad_rank = test::error_message([] { supervised_loss(at::zeros({4, 3}), at::zeros({4, 3})); });
  EXPECT_NE(bad_rank.find("predicted: expected shape [B,N,3]"), std::string::npos) << bad_rank;
  const std::string bad_mask = test::error_message([] {
    supervised_loss(at::zeros({1, 4, 3}), at::zeros({1, 4, 3}), at::ones({1, 5}));
  });
  EXPECT_NE(bad_mask.find("mask: expected shape [B,N]"), std::string::npos) << bad_mask;
}

TEST(MotionGateLoss, IsTheCrossEntropyAgainstWhetherThePointMoves) {
  // Flows of norm 0, 0.1 and 0.02 against a 0.05 m threshold: moving = 0, 1, 0. Logits 0, 2, -1:
  // -log(1 - sigmoid(0)) = log 2, -log sigmoid(2) = log(1 + e^-2), -log(1 - sigmoid(-1)) = log(1 + e^-1).
  const at::Tensor truth = at::tensor({0., 0., 0., 0., 0.06, 0.08, 0.02, 0., 0.}, at::kDouble).view({1, 3, 3});
  const at::Tensor logit = at::tensor({0., 2., -1.}, at::kDouble).view({1, 3});
  const double l0 = std::log(2.0), l1 = std::log1p(std::exp(-2.0)), l2 = std::log1p(std::exp(-1.0));
  EXPECT_NEAR(motion_gate_loss(logit, truth, 0.05).item<double>(), (l0 + l1 + l2) / 3, 1e-12);
  const at::Tensor mask = at::tensor({1, 1, 0}, at::kInt).view({1, 3});
  EXPECT_NEAR(motion_gate_loss(logit, truth, 0.05, mask).item<double>(), (l0 + l1) / 2, 1e-12);
  // A threshold above 0.1 m makes every point static: -log(1 - sigmoid(2)) = log(1 + e^2).
  EXPECT_NEAR(motion_gate_loss(logit, truth, 0.2).item<double>(), (l0 + std::log1p(std::exp(2.0)) + l2) / 3, 1e-12);
  // Stable far out: a confident right answer costs nothing, a confident wrong one its logit.
  const at::Tensor far = at::tensor({-200., 200., 200.}, at::kDouble).view({1, 3});
  EXPECT_NEAR(motion_gate_loss(far, truth, 0.05, mask).item<double>(), 0.0, 1e-12);
  EXPECT_NEAR(motion_gate_loss(far, truth, 0.05).item<double>(), 200.0 / 3, 1e-9);
}

TEST(MotionGateLoss, GradientMatchesCentralDifferencesAndBadInputsAreNamed) {
  const at::Tensor truth = test::uniform_features(2, 5, 3, 7, at::kDouble) * 0.2;
  const auto result = test::numeric_gradcheck([&](const at::Tensor& z) { return motion_gate_loss(z, truth, 0.1); },
                                              test::uniform_features(2, 5, 1, 8, at::kDouble).view({2, 5}) * 4);
  EXPECT_LT(result.max_abs_error, 1e-8);
  EXPECT_GT(result.max_abs_grad, 1e-3);
  const std::string shape = test::error_message([] { motion_gate_loss(at::zeros({1, 4}), at::zeros({1, 5, 3}), 0.1); });
  EXPECT_NE(shape.find("logit: expected shape [B,N] = [1,5]"), std::string::npos) << shape;
  const std::string threshold = test::error_message([] {
    motion_gate_loss(at::zeros({1, 4}), at::zeros({1, 4, 3}), 0);
  });
  EXPECT_NE(threshold.find("threshold must be a finite number > 0"), std::string::npos) << threshold;
}

TEST(EpeLoss, IsTheMeanEndPointError) {
  // Errors (1,2,2) and (0,0,1): norms 3 and 1 -> mean 2 (the squared form would give 5).
  const at::Tensor predicted = at::tensor({1.f, 2.f, 2.f, 0.f, 0.f, 1.f}).view({1, 2, 3});
  EXPECT_NEAR(epe_loss(predicted, at::zeros({1, 2, 3})).item<float>(), 2.f, 1e-6f);
  const at::Tensor mask = at::tensor({0, 1}, at::kInt).view({1, 2});
  EXPECT_NEAR(epe_loss(predicted, at::zeros({1, 2, 3}), mask).item<float>(), 1.f, 1e-6f);
  EXPECT_FLOAT_EQ(epe_loss(predicted, at::zeros({1, 2, 3}), at::zeros({1, 2})).item<float>(), 0.f);
}

TEST(EpeLoss, GradientMatchesCentralDifferencesAndIsFiniteAtAnExactMatch) {
  const at::Tensor truth = test::uniform_features(2, 5, 3, 3, at::kDouble);
  const auto result = test::numeric_gradcheck([&](const at::Tensor& p) { return epe_loss(p, truth); },
                                              test::uniform_features(2, 5, 3, 4, at::kDouble));
  EXPECT_LT(result.max_abs_error, 1e-7);
  EXPECT_GT(result.max_abs_grad, 1e-3);
  const at::Tensor exact = truth.clone().requires_grad_(true);
  epe_loss(exact, truth).backward();
  EXPECT_TRUE(at::isfinite(exact.grad()).all().item<bool>());
}

TEST(BerhuLoss, IsLinearBelowTheThresholdAndQuadraticAbove) {
  // Errors 3 and 1 with c = 2: 1 stays 1, 3 becomes (9 + 4) / 4 = 3.25 -> mean 2.125.
  const at::Tensor predicted = at::tensor({1.f, 2.f, 2.f, 0.f, 0.f, 1.f}).view({1, 2, 3});
  EXPECT_NEAR(berhu_loss(predicted, at::zeros({1, 2, 3}), 2.0).item<float>(), 2.125f, 1e-6f);
  // Continuous at c: an error of exactly c costs c on both branches.
  const at::Tensor at_c = at::tensor({0.f, 0.5f, 0.f}).view({1, 1, 3});
  EXPECT_NEAR(berhu_loss(at_c, at::zeros({1, 1, 3}), 0.5).item<float>(), 0.5f, 1e-6f);
  EXPECT_NEAR(berhu_loss(at_c * 1.0001, at::zeros({1, 1, 3}), 0.5).item<float>(), 0.50005f, 1e-5f);
  const at::Tensor mask = at::tensor({0, 1}, at::kInt).view({1, 2});
  EXPECT_NEAR(berhu_loss(predicted, at::zeros({1, 2, 3}), 2.0, mask).item<float>(), 1.f, 1e-6f);
  EXPECT_THROW(berhu_loss(predicted, at::zeros({1, 2, 3}), 0.0), c10::Error);
}

TEST(BerhuLoss, GradientMatchesCentralDifferences) {
  const at::Tensor truth = test::uniform_features(2, 5, 3, 3, at::kDouble);
  const auto result = test::numeric_gradcheck([&](const at::Tensor& p) { return berhu_loss(p, truth, 0.4); },
                                              test::uniform_features(2, 5, 3, 4, at::kDouble));
  EXPECT_LT(result.max_abs_error, 1e-7);
  EXPECT_GT(result.max_abs_grad, 1e-3);
}

}  // namespace
}  // namespace sceneflow::losses
