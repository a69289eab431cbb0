#pragma once
/// Test-time optimisation: the paper's self-supervised objective (nearest-neighbour + anchored cycle
/// consistency, losses/self_supervised_loss.hpp) minimised on the pair itself. A copy of the network is
/// fine-tuned for a few Adam steps on examples drawn from the pair, exactly as the network sees it (ground
/// removed, frame 2 ego-compensated, within its range and field of view, centred), and the copy then predicts
/// the pair under the usual protocol. No label is read; the caller's network is left untouched.
///
/// Examples: for the patch protocol, `batch_size` patches of `num_points` points of each frame nearest a random
/// frame-1 seed, centred on their frame-1 mean (as training draws them); otherwise random subsets of
/// `num_points` points of each frame. Batch normalisation keeps its running statistics (eval mode): the
/// examples of one pair are too alike for batch statistics.

#include <cstdint>

#include "sceneflow/core/point_cloud.hpp"
#include "sceneflow/infer/predict.hpp"
#include "sceneflow/losses/self_supervised_loss.hpp"
#include "sceneflow/nn/flownet3d.hpp"

namespace sceneflow::infer {

struct TestTimeOptions {
  std::int64_t steps = 20;        ///< Adam steps on the pair
  double lr = 1e-4;               ///< Adam learning rate
  std::int64_t batch_size = 4;    ///< examples per step
  losses::SelfSupervisedLossOptions loss;  ///< the paper's weights: w_nn = w_cycle = 1, λ = 0.5
  std::uint64_t seed = 0;         ///< draws of the examples

  /// Throws core::ConfigError naming "<prefix>.steps" etc.
  void validate(const std::string& prefix = "tto") const;
};

/// What the optimisation did: the objective on the first and the last step's examples.
struct TestTimeStats {
  double first_loss = 0;
  double last_loss = 0;
  bool diverged = false;  ///< the objective became non-finite: the network as it came predicted instead
};

/// A copy of `model` with the same options, parameters and buffers (batch-norm statistics).
nn::FlowNet3D copy_model(const nn::FlowNet3D& model);

/// Fine-tunes a copy of `model` on `pair` (under `options`: ground, ego motion, domain, protocol, N) and returns
/// the copy's prediction. Throws as predict_flow does; `stats`, when given, receives the losses.
FlowPrediction predict_flow_test_time(const nn::FlowNet3D& model, const core::FramePair& pair,
                                      const InferenceOptions& options, const TestTimeOptions& tto,
                                      TestTimeStats* stats = nullptr);

}  // namespace sceneflow::infer
