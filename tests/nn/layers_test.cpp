// The per-point projection of layer 0, the max-before-ReLU order and eval-mode batch-norm folding against the
// literal concat-then-MLP of the original (tests/support/naive_flownet3d_layers.hpp), in float64.

#include <ATen/ATen.h>
#include <ATen/Parallel.h>
#include <gtest/gtest.h>

#include <memory>

#include "sceneflow/nn/feature_propagation.hpp"
#include "sceneflow/nn/flow_embedding.hpp"
#include "sceneflow/nn/set_conv.hpp"
#include "sceneflow/nn/set_upconv.hpp"
#include "sceneflow/nn/shared_mlp.hpp"
#include "sceneflow/ops/knn.hpp"
#include "sceneflow/ops/three_interpolate.hpp"
#include "small_model.hpp"
#include "support/naive_flownet3d_layers.hpp"
#include "support/synthetic_clouds.hpp"

namespace sceneflow {
namespace {

constexpr double kTol = 1e-9;

double max_abs_diff(const at::Tensor& a, const at::Tensor& b) {
  return (a.to(at::kDouble) - b.to(at::kDouble)).abs().max().item<double>();
}

// 0: training (batch statistics), 1: eval with autograd, 2: eval under NoGradGuard (fused ReLU path).
class LayerModes : public ::testing::TestWithParam<int> {
 protected:
  void SetUp() override {
    if (GetParam() == 2) guard_ = std::make_unique<at::NoGradGuard>();
  }
  std::unique_ptr<at::NoGradGuard> guard_;
};

TEST_P(LayerModes, SetConvEqualsConcatThenMlp) {
  const bool training = GetParam() == 0;
  nn::SetConv layer(nn::SetConvOptions(24, 6.0, 8, {8, 12, 16}), 4, 0.1, 1e-3);
  layer->to(at::kDouble);
  test::randomize_batch_norm(*layer->mlp, 11);
  layer->train(training);
  const at::Tensor xyz = test::uniform_cloud(2, 60, 1, at::kDouble, 10.0, 10.0, 2.0);
  const at::Tensor feats = test::uniform_features(2, 60, 4, 2, at::kDouble);
  auto [centres, idx] = layer->sample_and_group(xyz);
  const at::Tensor expected = test::naive_set_conv(*layer->mlp, xyz, feats, centres, idx, training);
  const at::Tensor got = layer->forward_grouped(xyz, feats, centres, idx);
  ASSERT_EQ(got.sizes(), (at::IntArrayRef{2, 24, 16}));
  EXPECT_LT(max_abs_diff(got, expected), kTol);
}

TEST_P(LayerModes, SetConvWithoutFeaturesEqualsConcatThenMlp) {
  const bool training = GetParam() == 0;
  nn::SetConv layer(nn::SetConvOptions(16, 4.0, 6, {8, 8}).knn(true), 0, 0.1, 1e-3);
  layer->to(at::kDouble);
  test::randomize_batch_norm(*layer->mlp, 12);
  layer->train(training);
  const at::Tensor xyz = test::uniform_cloud(1, 40, 3, at::kDouble, 10.0, 10.0, 2.0);
  auto [centres, idx] = layer->sample_and_group(xyz);
  const at::Tensor expected = test::naive_set_conv(*layer->mlp, xyz, at::Tensor(), centres, idx, training);
  EXPECT_LT(max_abs_diff(layer->forward_grouped(xyz, at::Tensor(), centres, idx), expected), kTol);
}

TEST_P(LayerModes, FlowEmbeddingEqualsConcatThenMlpInOriginalColumnOrder) {
  const bool training = GetParam() == 0;
  nn::FlowEmbedding layer(nn::FlowEmbeddingOptions().nsample(10).mlp({12, 8}), 5, 0.1, 1e-3);
  layer->to(at::kDouble);
  test::randomize_batch_norm(*layer->mlp, 13);
  layer->train(training);
  const at::Tensor xyz1 = test::uniform_cloud(2, 30, 4, at::kDouble, 5.0, 5.0, 1.0);
  const at::Tensor xyz2 = test::uniform_cloud(2, 25, 5, at::kDouble, 5.0, 5.0, 1.0);
  const at::Tensor f1 = test::uniform_features(2, 30, 5, 6, at::kDouble);
  const at::Tensor f2 = test::uniform_features(2, 25, 5, 7, at::kDouble);
  const at::Tensor idx = layer->group(xyz1, xyz2);
  const at::Tensor expected = test::naive_flow_embedding(*layer->mlp, xyz1, f1, xyz2, f2, idx, training);
  const at::Tensor got = layer->forward(xyz1, f1, xyz2, f2);
  ASSERT_EQ(got.sizes(), (at::IntArrayRef{2, 30, 8}));
  EXPECT_LT(max_abs_diff(got, expected), kTol);
}

TEST_P(LayerModes, SetUpConvEqualsConcatThenMlp) {
  const bool training = GetParam() == 0;
  nn::SetUpConv layer(nn::SetUpConvOptions(1.2, {8, 12}, {10}).nsample(4), 6, 3, 0.1, 1e-3);
  layer->to(at::kDouble);
  test::randomize_batch_norm(*layer->mlp, 14);
  test::randomize_batch_norm(*layer->mlp2, 15);
  layer->train(training);
  const at::Tensor fine = test::uniform_cloud(2, 40, 8, at::kDouble, 5.0, 5.0, 1.0);
  const at::Tensor coarse = test::uniform_cloud(2, 12, 9, at::kDouble, 5.0, 5.0, 1.0);
  const at::Tensor ff = test::uniform_features(2, 40, 3, 10, at::kDouble);
  const at::Tensor cf = test::uniform_features(2, 12, 6, 11, at::kDouble);
  const at::Tensor idx = layer->group(fine, coarse);
  const at::Tensor expected =
      test::naive_set_upconv(layer->mlp.get(), *layer->mlp2, fine, coarse, ff, cf, idx, training);
  const at::Tensor got = layer->forward(fine, coarse, ff, cf);
  ASSERT_EQ(got.sizes(), (at::IntArrayRef{2, 40, 10}));
  EXPECT_LT(max_abs_diff(got, expected), kTol);
}

TEST_P(LayerModes, SetUpConvWithoutFirstMlpPoolsGroupedInputs) {
  const bool training = GetParam() == 0;
  nn::SetUpConv layer(nn::SetUpConvOptions(2.4, {}, {9, 7}).nsample(3), 5, 4, 0.1, 1e-3);
  layer->to(at::kDouble);
  test::randomize_batch_norm(*layer->mlp2, 16);
  layer->train(training);
  EXPECT_FALSE(layer->mlp);
  const at::Tensor fine = test::uniform_cloud(1, 20, 12, at::kDouble, 5.0, 5.0, 1.0);
  const at::Tensor coarse = test::uniform_cloud(1, 8, 13, at::kDouble, 5.0, 5.0, 1.0);
  const at::Tensor ff = test::uniform_features(1, 20, 4, 14, at::kDouble);
  const at::Tensor cf = test::uniform_features(1, 8, 5, 15, at::kDouble);
  const at::Tensor idx = layer->group(fine, coarse);
  const at::Tensor expected = test::naive_set_upconv(nullptr, *layer->mlp2, fine, coarse, ff, cf, idx, training);
  EXPECT_LT(max_abs_diff(layer->forward(fine, coarse, ff, cf), expected), kTol);
}

TEST_P(LayerModes, FeaturePropagationEqualsInterpolateConcatThenMlp) {
  const bool training = GetParam() == 0;
  nn::FeaturePropagation layer(std::vector<std::int64_t>{8, 6}, 7, 3, 0.1, 1e-3);
  layer->to(at::kDouble);
  test::randomize_batch_norm(*layer->mlp, 17);
  layer->train(training);
  const at::Tensor fine = test::uniform_cloud(2, 50, 18, at::kDouble, 5.0, 5.0, 1.0);
  const at::Tensor coarse = test::uniform_cloud(2, 15, 19, at::kDouble, 5.0, 5.0, 1.0);
  const at::Tensor ff = test::uniform_features(2, 50, 3, 20, at::kDouble);
  const at::Tensor cf = test::uniform_features(2, 15, 7, 21, at::kDouble);
  const at::Tensor interpolated = ops::three_interpolate(fine, coarse, cf);
  const at::Tensor expected = test::naive_mlp(*layer->mlp, at::cat({interpolated, ff}, 2), training);
  const at::Tensor got = layer->forward(fine, coarse, ff, cf);
  ASSERT_EQ(got.sizes(), (at::IntArrayRef{2, 50, 6}));
  EXPECT_LT(max_abs_diff(got, expected), kTol);
}

INSTANTIATE_TEST_SUITE_P(TrainAndEval, LayerModes, ::testing::Values(0, 1, 2), [](const auto& info) {
  return std::string(info.param == 0 ? "Training" : info.param == 1 ? "Eval" : "EvalNoGrad");
});

// Gradients of the projected/fused path (gather_add scatter, int32-argmax max-pool) against autograd through the
// literal reference, in training mode.
TEST(LayerGradients, FlowEmbeddingGradientsEqualTheLiteralReference) {
  nn::FlowEmbedding layer(nn::FlowEmbeddingOptions().nsample(6).mlp({10, 7}), 4, 0.1, 1e-3);
  layer->to(at::kDouble);
  test::randomize_batch_norm(*layer->mlp, 23);
  const at::Tensor xyz1 = test::uniform_cloud(2, 20, 24, at::kDouble, 5.0, 5.0, 1.0);
  const at::Tensor xyz2 = test::uniform_cloud(2, 18, 25, at::kDouble, 5.0, 5.0, 1.0);
  const at::Tensor f1 = test::uniform_features(2, 20, 4, 26, at::kDouble).requires_grad_();
  const at::Tensor f2 = test::uniform_features(2, 18, 4, 27, at::kDouble).requires_grad_();
  const at::Tensor r = test::uniform_features(2, 20, 7, 28, at::kDouble);
  const at::Tensor idx = layer->group(xyz1, xyz2);
  auto grads = [&](const at::Tensor& out) {
    layer->zero_grad();
    f1.mutable_grad() = at::Tensor();
    f2.mutable_grad() = at::Tensor();
    (out * r).sum().backward();
    return std::vector<at::Tensor>{f1.grad().clone(), f2.grad().clone(), layer->mlp->weight(0).grad().clone(),
                                   layer->mlp->weight(1).grad().clone(), layer->mlp->bn_weight(1).grad().clone()};
  };
  const auto fast = grads(layer->forward_grouped(xyz1, f1, xyz2, f2, idx));
  const auto slow = grads(test::naive_flow_embedding(*layer->mlp, xyz1, f1, xyz2, f2, idx, true));
  for (std::size_t i = 0; i < fast.size(); ++i) EXPECT_LT(max_abs_diff(fast[i], slow[i]), kTol) << i;
}

TEST(LayerGradients, SetConvGradientsEqualTheLiteralReference) {
  nn::SetConv layer(nn::SetConvOptions(12, 3.0, 5, {6, 9}), 3, 0.1, 1e-3);
  layer->to(at::kDouble);
  const at::Tensor xyz = test::uniform_cloud(1, 40, 29, at::kDouble, 6.0, 6.0, 1.0);
  const at::Tensor feats = test::uniform_features(1, 40, 3, 30, at::kDouble).requires_grad_();
  const at::Tensor r = test::uniform_features(1, 12, 9, 31, at::kDouble);
  auto [centres, idx] = layer->sample_and_group(xyz);
  auto grads = [&](const at::Tensor& out) {
    layer->zero_grad();
    feats.mutable_grad() = at::Tensor();
    (out * r).sum().backward();
    return std::vector<at::Tensor>{feats.grad().clone(), layer->mlp->weight(0).grad().clone(),
                                   layer->mlp->bn_bias(0).grad().clone()};
  };
  const auto fast = grads(layer->forward_grouped(xyz, feats, centres, idx));
  const auto slow = grads(test::naive_set_conv(*layer->mlp, xyz, feats, centres, idx, true));
  for (std::size_t i = 0; i < fast.size(); ++i) EXPECT_LT(max_abs_diff(fast[i], slow[i]), kTol) << i;
}

// Gradients with respect to the input points, through the sampled centres as well as the neighbours, against
// central differences of the whole layer (sampling and grouping included; k-NN grouping has no radius edge).
TEST(LayerGradients, SetConvPointGradientsMatchFiniteDifferences) {
  nn::SetConvOptions options(12, 3.0, 5, {6, 9});
  options.knn(true);
  nn::SetConv layer(options, 0, 0.1, 1e-3);
  layer->to(at::kDouble);
  const at::Tensor xyz = test::uniform_cloud(1, 40, 29, at::kDouble, 6.0, 6.0, 1.0).requires_grad_();
  const at::Tensor r = test::uniform_features(1, 12, 9, 31, at::kDouble);
  const auto loss = [&](const at::Tensor& points) { return (layer->forward(points, at::Tensor()).features * r).sum(); };
  loss(xyz).backward();
  const at::Tensor analytic = xyz.grad().clone();
  at::NoGradGuard no_grad;
  const double eps = 1e-6;
  for (std::int64_t i = 0; i < xyz.numel(); i += 7) {
    at::Tensor plus = xyz.detach().clone(), minus = xyz.detach().clone();
    plus.view({-1})[i] += eps;
    minus.view({-1})[i] -= eps;
    const double numeric = (loss(plus).item<double>() - loss(minus).item<double>()) / (2 * eps);
    const double a = analytic.view({-1})[i].item<double>();
    EXPECT_NEAR(a, numeric, 1e-5 * std::max(1.0, std::abs(numeric))) << "coordinate " << i;
  }
}

// The oneDNN backward takes a different route with one LibTorch thread; check both.
class SharedMlpThreads : public ::testing::TestWithParam<int> {
 protected:
  void SetUp() override {
    saved_ = at::get_num_threads();
    at::set_num_threads(GetParam());
  }
  void TearDown() override { at::set_num_threads(saved_); }
  int saved_ = 1;
};

TEST_P(SharedMlpThreads, Float32PathMatchesFloat64ForwardAndGradients) {
  // Enough rows to take the oneDNN route in float32.
  nn::SharedMlp mlp(nn::SharedMlpOptions(19, {32, 24}));
  test::randomize_batch_norm(*mlp, 3);
  const at::Tensor x64 = test::uniform_features(1, 512, 19, 4, at::kDouble).view({512, 19});
  const at::Tensor x32 = x64.to(at::kFloat).requires_grad_();
  const at::Tensor y32 = mlp->forward(x32);
  const at::Tensor g = test::uniform_features(1, 512, 24, 5, at::kDouble).view({512, 24});
  (y32 * g.to(at::kFloat)).sum().backward();
  const at::Tensor grad_w32 = mlp->weight(0).grad().clone();
  const at::Tensor grad_x32 = x32.grad().clone();

  mlp->zero_grad();
  mlp->to(at::kDouble);
  const at::Tensor x = x64.clone().requires_grad_();
  const at::Tensor y = mlp->forward(x);
  (y * g).sum().backward();
  EXPECT_LT(max_abs_diff(y32, y), 1e-4);
  EXPECT_LT(max_abs_diff(grad_x32, x.grad()), 1e-3);
  EXPECT_LT(max_abs_diff(grad_w32, mlp->weight(0).grad()), 1e-3 * mlp->weight(0).grad().abs().max().item<double>());
}

INSTANTIATE_TEST_SUITE_P(OneAndTwo, SharedMlpThreads, ::testing::Values(1, 2));

TEST(SharedMlp, TrainingUpdatesRunningStatisticsWithMomentum) {
  nn::SharedMlp mlp(nn::SharedMlpOptions(3, {4}).bn_momentum(0.25));
  mlp->to(at::kDouble);
  const at::Tensor x = test::uniform_features(1, 100, 3, 6, at::kDouble).view({100, 3});
  mlp->forward(x);
  const at::Tensor z = at::matmul(x, mlp->weight(0).detach().t()) + mlp->bias(0).detach();
  const at::Tensor expected_mean = 0.25 * z.mean(0);
  const at::Tensor expected_var = 0.75 + 0.25 * z.var(0, /*unbiased=*/true);
  EXPECT_LT(max_abs_diff(mlp->running_mean(0), expected_mean), kTol);
  EXPECT_LT(max_abs_diff(mlp->running_var(0), expected_var), kTol);
}

TEST(SharedMlp, EvalFoldsBatchNormIntoTheLinearMap) {
  nn::SharedMlp mlp(nn::SharedMlpOptions(5, {6}));
  mlp->to(at::kDouble);
  test::randomize_batch_norm(*mlp, 7);
  mlp->eval();
  auto [w, b] = mlp->layer_map(0);
  const at::Tensor x = test::uniform_features(1, 9, 5, 8, at::kDouble).view({9, 5});
  const at::Tensor expected = test::naive_mlp(*mlp, x, false);
  EXPECT_LT(max_abs_diff(at::relu(at::matmul(x, w.t()) + b), expected), kTol);
}

}  // namespace
}  // namespace sceneflow
