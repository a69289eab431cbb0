#include "sceneflow/nn/flownet3d.hpp"

#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include "small_model.hpp"
#include "support/synthetic_clouds.hpp"

namespace sceneflow {
namespace {

std::string torch_error(const std::function<void()>& f) {
  try {
    f();
  } catch (const c10::Error& e) {
    return e.what_without_backtrace();
  }
  return "no error";
}

TEST(FlowNet3D, OutputHasOneFlowPerFrame1PointWhenFramesDiffer) {
  nn::FlowNet3D model(test::small_options());
  const at::Tensor pos1 = test::uniform_cloud(2, 96, 1, at::kFloat, 4.0, 4.0, 1.0);
  const at::Tensor pos2 = test::uniform_cloud(2, 80, 2, at::kFloat, 4.0, 4.0, 1.0);
  const at::Tensor flow = model->forward(pos1, pos2);
  EXPECT_EQ(flow.sizes(), (at::IntArrayRef{2, 96, 3}));
  EXPECT_TRUE(at::isfinite(flow).all().item<bool>());
  const at::Tensor flow21 = model->forward(pos2, pos1);
  EXPECT_EQ(flow21.sizes(), (at::IntArrayRef{2, 80, 3}));
}

TEST(FlowNet3D, BatchOfOneEqualsTheSameItemInALargerBatchInEval) {
  nn::FlowNet3D model(test::small_options());
  test::randomize_batch_norm(model, 5);
  model->eval();
  at::NoGradGuard no_grad;
  const at::Tensor pos1 = test::uniform_cloud(3, 70, 3, at::kFloat, 4.0, 4.0, 1.0);
  const at::Tensor pos2 = test::uniform_cloud(3, 70, 4, at::kFloat, 4.0, 4.0, 1.0);
  const at::Tensor col1 = test::uniform_features(3, 70, 3, 5, at::kFloat);
  const at::Tensor col2 = test::uniform_features(3, 70, 3, 6, at::kFloat);
  const at::Tensor all = model->forward(pos1, pos2, col1, col2);
  const at::Tensor one =
      model->forward(pos1.narrow(0, 1, 1), pos2.narrow(0, 1, 1), col1.narrow(0, 1, 1), col2.narrow(0, 1, 1));
  EXPECT_EQ(one.sizes(), (at::IntArrayRef{1, 70, 3}));
  EXPECT_LT((all.narrow(0, 1, 1) - one).abs().max().item<double>(), 1e-5);
}

TEST(FlowNet3D, EvalGivesTheSameFlowWithAndWithoutAutograd) {
  // Equal frame sizes run both frames as one batch outside training, and NoGradGuard fuses ReLUs.
  nn::FlowNet3D model(test::small_options());
  test::randomize_batch_norm(model, 8);
  model->eval();
  const at::Tensor pos1 = test::uniform_cloud(2, 72, 15, at::kFloat, 4.0, 4.0, 1.0);
  const at::Tensor pos2 = test::uniform_cloud(2, 72, 16, at::kFloat, 4.0, 4.0, 1.0);
  const at::Tensor with_grad = model->forward(pos1, pos2).detach();
  at::NoGradGuard no_grad;
  EXPECT_LT((model->forward(pos1, pos2) - with_grad).abs().max().item<double>(), 1e-5);
  // Unequal sizes take the per-frame path.
  const at::Tensor shorter = pos2.narrow(1, 0, 66).contiguous();
  EXPECT_EQ(model->forward(pos1, shorter).sizes(), (at::IntArrayRef{2, 72, 3}));
}

TEST(FlowNet3D, MissingFeaturesMeanZeros) {
  nn::FlowNet3D model(test::small_options());
  model->eval();
  at::NoGradGuard no_grad;
  const at::Tensor pos1 = test::uniform_cloud(1, 64, 7, at::kFloat, 4.0, 4.0, 1.0);
  const at::Tensor pos2 = test::uniform_cloud(1, 64, 8, at::kFloat, 4.0, 4.0, 1.0);
  const at::Tensor zeros = at::zeros({1, 64, 3});
  EXPECT_TRUE(at::equal(model->forward(pos1, pos2), model->forward(pos1, pos2, zeros, zeros)));
}

TEST(FlowNet3D, ModelWithoutInputFeaturesRuns) {
  nn::FlowNet3D model(test::small_options().in_features(0));
  const at::Tensor pos1 = test::uniform_cloud(1, 64, 9, at::kFloat, 4.0, 4.0, 1.0);
  EXPECT_EQ(model->forward(pos1, pos1 + 0.1).sizes(), (at::IntArrayRef{1, 64, 3}));
}

TEST(FlowNet3D, DefaultModelRunsOnTheOriginalInputSize) {
  nn::FlowNet3D model;
  model->eval();
  at::NoGradGuard no_grad;
  const at::Tensor pos1 = test::uniform_cloud(1, 2048, 10, at::kFloat, 30.0, 30.0, 3.0);
  const at::Tensor pos2 = test::uniform_cloud(1, 2048, 11, at::kFloat, 30.0, 30.0, 3.0);
  const at::Tensor flow = model->forward(pos1, pos2);
  EXPECT_EQ(flow.sizes(), (at::IntArrayRef{1, 2048, 3}));
  EXPECT_TRUE(at::isfinite(flow).all().item<bool>());
}

TEST(FlowNet3D, EveryTrainedParameterReceivesAGradient) {
  nn::FlowNet3D model(test::small_options());
  model->train();
  const at::Tensor pos1 = test::uniform_cloud(2, 80, 12, at::kFloat, 4.0, 4.0, 1.0);
  const at::Tensor pos2 = pos1 + 0.2;
  const at::Tensor col = test::uniform_features(2, 80, 3, 13, at::kFloat);
  const at::Tensor flow = model->forward(pos1, pos2, col, col);
  (flow - 0.2).pow(2).sum(2).mean().backward();
  std::int64_t frozen = 0;
  for (const auto& item : model->named_parameters()) {
    // A bias right before training-mode batch norm is not trained (BN removes it; its gradient is zero), and is
    // trained again in eval mode.
    const std::string& key = item.key();
    const bool bias_before_bn = key.find(".conv") != std::string::npos && key.size() > 5 &&
                                key.compare(key.size() - 5, 5, "_bias") == 0 && key.rfind("fc2.", 0) != 0;
    EXPECT_EQ(item.value().requires_grad(), !bias_before_bn) << key;
    if (bias_before_bn) {
      EXPECT_FALSE(item.value().grad().defined()) << key;
      ++frozen;
      continue;
    }
    ASSERT_TRUE(item.value().grad().defined()) << key;
    EXPECT_GT(item.value().grad().abs().sum().item<double>(), 0.0) << key;
    EXPECT_TRUE(at::isfinite(item.value().grad()).all().item<bool>()) << key;
  }
  EXPECT_GT(frozen, 10);
  model->eval();
  for (const auto& item : model->named_parameters()) EXPECT_TRUE(item.value().requires_grad()) << item.key();
}

TEST(FlowNet3D, AMotionGateScalesTheUngatedFlowByTheSigmoidOfItsLogit) {
  // The gate is drawn after every other layer, so a gated and an ungated model of one seed share those weights.
  nn::FlowNet3D plain(test::small_options().init_seed(21));
  nn::FlowNet3D gated(test::small_options().init_seed(21).motion_gate(true));
  test::randomize_batch_norm(plain, 30);
  test::randomize_batch_norm(gated, 30);
  plain->eval();
  gated->eval();
  at::NoGradGuard no_grad;
  const at::Tensor pos1 = test::uniform_cloud(2, 72, 22, at::kFloat, 4.0, 4.0, 1.0);
  const at::Tensor pos2 = test::uniform_cloud(2, 72, 23, at::kFloat, 4.0, 4.0, 1.0);
  const at::Tensor reference = plain->forward(pos1, pos2);
  // A new gate is open and the same everywhere: sigmoid(3) of the ungated flow.
  const nn::FlowNet3DOutput fresh = gated->forward_parts(pos1, pos2);
  EXPECT_TRUE(at::allclose(fresh.gate_logit, at::full({2, 72}, 3.0f)));
  EXPECT_LT((fresh.flow - reference / (1 + std::exp(-3.0))).abs().max().item<double>(), 1e-6);
  // A trained gate differs from point to point; the flow is still the ungated one times sigmoid(logit).
  at::manual_seed(24);
  gated->gate->weight(0).uniform_(-8, 8);
  const nn::FlowNet3DOutput parts = gated->forward_parts(pos1, pos2);
  EXPECT_GT((parts.gate_logit.max() - parts.gate_logit.min()).item<double>(), 0.5);
  EXPECT_LT((parts.flow - reference * at::sigmoid(parts.gate_logit).unsqueeze(2)).abs().max().item<double>(), 1e-6);
  EXPECT_TRUE(at::equal(gated->forward(pos1, pos2), parts.flow));
  // Ungated models report no logits.
  EXPECT_FALSE(plain->forward_parts(pos1, pos2).gate_logit.defined());
}

TEST(FlowNet3D, TheGateTrainsOnDetachedFeaturesUnlessToldToShapeThem) {
  nn::FlowNet3D model(test::small_options().motion_gate(true));
  model->train();
  const at::Tensor pos1 = test::uniform_cloud(2, 72, 25, at::kFloat, 4.0, 4.0, 1.0);
  const at::Tensor pos2 = pos1 + 0.1;
  {
    at::NoGradGuard no_grad;
    at::manual_seed(26);
    model->gate->weight(0).uniform_(-1, 1);  // a new gate's zero weights would pass no gradient back at all
  }
  for (const bool shapes : {false, true}) {
    model->set_gate_shapes_features(shapes);
    model->zero_grad();
    model->forward_parts(pos1, pos2).gate_logit.sum().backward();
    EXPECT_TRUE(model->gate->weight(0).grad().defined());
    const at::Tensor& trunk = model->fc1->weight(0).grad();
    EXPECT_EQ(trunk.defined() && trunk.abs().sum().item<double>() > 0, shapes);
  }
}

TEST(FlowNet3D, InitialisationFollowsTheSeed) {
  nn::FlowNet3D a(test::small_options().init_seed(3));
  nn::FlowNet3D b(test::small_options().init_seed(3));
  nn::FlowNet3D c(test::small_options().init_seed(4));
  const at::Tensor wa = a->sa2->mlp->weight(1), wb = b->sa2->mlp->weight(1), wc = c->sa2->mlp->weight(1);
  EXPECT_TRUE(at::equal(wa, wb));
  EXPECT_FALSE(at::equal(wa, wc));
  // Xavier-uniform bound sqrt(6 / (fan_in + fan_out)) for the 16 -> 16 layer.
  EXPECT_LE(wa.abs().max().item<double>(), std::sqrt(6.0 / 32.0));
}

TEST(FlowNet3D, RejectsBadInputsWithClearMessages) {
  nn::FlowNet3D model(test::small_options());
  const at::Tensor good = test::uniform_cloud(1, 64, 14, at::kFloat, 4.0, 4.0, 1.0);
  EXPECT_NE(torch_error([&] {
              model->forward(good.view({64, 3}), good);
            }).find("pos1 must be [B,N,3]"),
            std::string::npos);
  EXPECT_NE(torch_error([&] {
              model->forward(good, good.narrow(1, 0, 30));
            }).find("pos2 has 30 points per cloud but the model samples sa1.npoint = 64"),
            std::string::npos);
  at::Tensor nan = good.clone();
  nan[0][5][1] = std::nan("");
  EXPECT_NE(torch_error([&] { model->forward(nan, good); }).find("pos1 contains NaN"), std::string::npos);
  EXPECT_NE(torch_error([&] {
              model->forward(good, at::cat({good, good}, 0));
            }).find("same batch size"),
            std::string::npos);
  EXPECT_NE(torch_error([&] {
              model->forward(good, good, at::zeros({1, 64, 2}));
            }).find("features1 must be [1,64,3]"),
            std::string::npos);
  EXPECT_NE(torch_error([&] { model->forward(good.to(at::kInt), good); }).find("float32 or float64"),
            std::string::npos);
}

}  // namespace
}  // namespace sceneflow
