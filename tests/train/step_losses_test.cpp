#include "sceneflow/train/step_losses.hpp"

#include <ATen/ATen.h>
#include <gtest/gtest.h>
#include <torch/csrc/autograd/grad_mode.h>

#include <cmath>

#include "nn/small_model.hpp"

namespace sceneflow::train {
namespace {

// The anchored cycle of Section 3 written out with a brute-force nearest neighbour: the forward pass sees
// (colour1, colour2), the reverse pass from the anchored points back onto frame 1 sees (colour1, colour1).
struct ReferenceTerms {
  double nn = 0, cycle = 0;
};
ReferenceTerms reference_terms(nn::FlowNet3D& model, const Batch& batch, const at::Tensor& reverse_target_colour) {
  const at::Tensor flow = model->forward(batch.pos1, batch.pos2, batch.color1, batch.color2);
  const at::Tensor moved = batch.pos1 + flow;
  const at::Tensor nearest = at::cdist(moved, batch.pos2).argmin(2);
  const at::Tensor neighbours = at::take_along_dim(batch.pos2, nearest.unsqueeze(2).expand({-1, -1, 3}), 1);
  const at::Tensor start = 0.5 * moved + 0.5 * neighbours;
  const at::Tensor reverse = model->forward(start, batch.pos1, batch.color1, reverse_target_colour);
  return {(moved - neighbours).pow(2).sum(2).mean().item<double>(),
          (start + reverse - batch.pos1).pow(2).sum(2).mean().item<double>()};
}

TEST(StepLosses, ColourFeaturesGoWithTheirFramesInTheForwardAndTheCyclesReversePass) {
  at::manual_seed(4);
  const std::int64_t b = 2, n = 64;
  Batch batch;
  batch.pos1 = at::rand({b, n, 3}) * 8.0 - 4.0;
  batch.pos2 = batch.pos1 + at::tensor({0.3f, -0.1f, 0.0f}) + at::randn({b, n, 3}) * 0.02;
  batch.color1 = at::rand({b, n, 3});
  batch.color2 = at::rand({b, n, 3});
  batch.labeled = at::zeros({b}, at::kBool);
  nn::FlowNet3D model(test::small_options().init_seed(2));
  test::randomize_batch_norm(model, 6);
  model->eval();
  at::NoGradGuard no_grad;
  ObjectiveConfig objective;  // self-supervised: NN + anchored cycle, lambda 0.5
  const StepLosses got = compute_losses(model, batch, objective, at::kCPU);
  const ReferenceTerms want = reference_terms(model, batch, batch.color1);
  EXPECT_NEAR(got.nn.item<double>(), want.nn, 1e-5 * want.nn);
  EXPECT_NEAR(got.cycle.item<double>(), want.cycle, 1e-5 * want.cycle);
  // The tolerance tells the routings apart: frame 2's colours on the reverse pass give a cycle term at least ten
  // tolerances away.
  const ReferenceTerms wrong = reference_terms(model, batch, batch.color2);
  EXPECT_GT(std::abs(wrong.cycle - want.cycle), 1e-4 * want.cycle);

  // Supervised: the forward pass with both frames' colours.
  batch.flow = at::randn({b, n, 3}) * 0.3;
  batch.labeled = at::ones({b}, at::kBool);
  objective.type = ObjectiveType::kSupervised;
  const StepLosses supervised = compute_losses(model, batch, objective, at::kCPU);
  const at::Tensor flow = model->forward(batch.pos1, batch.pos2, batch.color1, batch.color2);
  EXPECT_TRUE(at::allclose(supervised.flow, flow, 1e-5, 1e-6));
  EXPECT_FALSE(at::allclose(model->forward(batch.pos1, batch.pos2), flow, 1e-3, 1e-4));  // colours matter
}

TEST(StepLosses, TheSupervisedLossAndValidationSkipPointsWhoseGroundTruthFrameTwoCannotShow) {
  at::manual_seed(5);
  const std::int64_t b = 2, n = 64;
  Batch batch;
  batch.pos1 = at::rand({b, n, 3}) * 8.0 - 4.0;
  batch.pos2 = batch.pos1 + at::randn({b, n, 3}) * 0.02;
  batch.flow = at::randn({b, n, 3});
  batch.labeled = at::ones({b}, at::kBool);
  batch.valid = at::rand({b, n}).gt(0.3);
  nn::FlowNet3D model(test::small_options().init_seed(2));
  model->eval();
  at::NoGradGuard no_grad;
  ObjectiveConfig objective;
  objective.type = ObjectiveType::kSupervised;
  const StepLosses l = compute_losses(model, batch, objective, at::kCPU);
  const at::Tensor squared = (l.flow - batch.flow).pow(2).sum(2);
  const double want = squared.masked_select(batch.valid).mean().item<double>();
  EXPECT_NEAR(l.supervised.item<double>(), want, 1e-5 * want);
  EXPECT_GT(std::abs(squared.mean().item<double>() - want), 1e-3 * want);  // the mask changed the term
  // An unlabeled slot stays out, whatever its mask says.
  batch.labeled[1] = false;
  const StepLosses one = compute_losses(model, batch, objective, at::kCPU);
  const double first = squared[0].masked_select(batch.valid[0]).mean().item<double>();
  EXPECT_NEAR(one.supervised.item<double>(), first, 1e-5 * first);
}

}  // namespace
}  // namespace sceneflow::train
