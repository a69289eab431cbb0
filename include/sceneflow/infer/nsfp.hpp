#pragma once
/// Neural Scene Flow Prior (Li, Kaesemodel Pontes, Lucey, NeurIPS 2021) as a per-pair optimisation baseline:
/// no training, an MLP flow field fitted to one pair. The published recipe:
///   f(p) = MLP(p), 3 → width (ReLU) → (hidden_layers − 1) × [width → width (ReLU)] → 3, PyTorch's default
///          Linear initialisation; a second MLP g of the same shape for the backward flow;
///   loss  = Chamfer(pos1 + f(pos1), pos2) + Chamfer(q − g(q), pos1) with q = pos1 + f(pos1), each Chamfer the
///           mean squared nearest-neighbour distance in both directions, terms of squared distance ≥
///           truncate_dist2 counted as 0 (the reference's truncated Chamfer), neighbours found on kd-trees;
///   Adam (lr 0.008) for up to max_iterations steps, stopped once the loss has not improved by min_delta for
///   `patience` steps; the flow of the step with the lowest loss is returned.

#include <cstdint>

#include "sceneflow/core/point_cloud.hpp"

namespace sceneflow::infer {

struct NsfpOptions {
  std::int64_t hidden_layers = 8;  ///< ReLU layers of `width` units
  std::int64_t width = 128;
  double lr = 0.008;
  std::int64_t max_iterations = 5000;
  std::int64_t patience = 100;
  double min_delta = 1e-4;
  float truncate_dist2 = 2.0f;  ///< m²
  bool backward_flow = true;    ///< the cycle term through g
  std::uint64_t seed = 1234;    ///< initial weights

  /// Throws core::ConfigError naming "<prefix>.width" etc.
  void validate(const std::string& prefix = "nsfp") const;
};

struct NsfpStats {
  std::int64_t iterations = 0;      ///< steps taken
  std::int64_t best_iteration = 0;  ///< the step whose flow is returned
  double best_loss = 0;
};

/// The NSFP flow [N1,3] of the points pos1 [N1,3] towards pos2 [N2,3] (both non-empty; pass the points to
/// fit, e.g. the non-ground ones). Throws core::Error on an empty cloud.
core::Points nsfp_flow(const core::Points& pos1, const core::Points& pos2, const NsfpOptions& options = {},
                       NsfpStats* stats = nullptr);

}  // namespace sceneflow::infer
