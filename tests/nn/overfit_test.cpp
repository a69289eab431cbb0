// The small configuration learns one synthetic pair (supervised loss, Adam), a check that the whole model,
// its gradients and batch norm train together. Labelled slow (about 5 s in Release).

#include <ATen/ATen.h>
#include <gtest/gtest.h>
#include <torch/optim/adam.h>

#include <cmath>

#include "sceneflow/nn/flownet3d.hpp"
#include "small_model.hpp"
#include "support/synthetic_clouds.hpp"

namespace sceneflow {
namespace {

// A random cloud moved rigidly (yaw 0.05 rad and a translation), with the points of one sub-box moving on by
// a further 0.25 m, like a car in a static scene.
std::pair<at::Tensor, at::Tensor> moving_pair(std::int64_t n) {
  const at::Tensor pos1 = test::uniform_cloud(1, n, 77, at::kFloat, 4.0, 4.0, 1.0).squeeze(0);
  const double c = std::cos(0.05), s = std::sin(0.05);
  const at::Tensor rot = at::tensor({c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0}, at::kDouble).view({3, 3}).to(at::kFloat);
  at::Tensor pos2 = at::matmul(pos1, rot.t()) + at::tensor({0.3f, -0.1f, 0.02f});
  const at::Tensor in_box = (pos1.select(1, 0) < 1.5) & (pos1.select(1, 1) < 1.5);
  pos2 = pos2 + in_box.unsqueeze(1).to(at::kFloat) * at::tensor({0.2f, 0.15f, 0.0f});
  return {pos1.unsqueeze(0), pos2.unsqueeze(0)};
}

TEST(FlowNet3DOverfit, SmallModelLearnsOnePairToEpeBelow2cm) {
  const auto [pos1, pos2] = moving_pair(128);
  const at::Tensor target = pos2 - pos1;
  nn::FlowNet3D model(test::small_options().init_seed(1));
  torch::optim::Adam adam(model->parameters(), torch::optim::AdamOptions(3e-3));
  model->train();
  for (int step = 0; step < 500; ++step) {
    adam.zero_grad();
    const at::Tensor loss = (model->forward(pos1, pos2) - target).pow(2).sum(2).mean();
    loss.backward();
    adam.step();
  }
  // Scored with batch statistics, as fitted: with one pair the coarse levels normalise 16-32 rows, and the
  // running (unbiased, lagging) statistics of eval mode differ from them by a few percent per layer, which
  // compounds over the 15 batch-norm layers of an untrained-scale network.
  at::NoGradGuard no_grad;
  const double epe = (model->forward(pos1, pos2) - target).norm(2, 2).mean().item<double>();
  EXPECT_LT(epe, 0.02);
}

}  // namespace
}  // namespace sceneflow
