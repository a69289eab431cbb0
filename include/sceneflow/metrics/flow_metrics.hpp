#pragma once
/// The scene-flow metrics of FlowNet3D and "Just Go with the Flow".
///
/// Over points i with end-point error e_i = ||d̂_i − d*_i|| and relative error
/// r_i = e_i / (||d*_i|| + 1e-10):
///   EPE3D      = mean e_i
///   ACC(0.05)  = share of points with e_i < 0.05 m or r_i < 0.05
///   ACC(0.1)   = share of points with e_i < 0.1 m  or r_i < 0.1
///   Outliers   = share of points with e_i > 0.3 m  or r_i > 0.1
/// The inequalities are strict; the authors' script uses <= for the accuracies,
/// which only differs on exact ties.

#include <cstdint>
#include <vector>

#include "sceneflow/core/point_cloud.hpp"

namespace sceneflow::metrics {

/// Sums from which every metric follows; add() accumulates over scenes so that
/// the totals are per-point over a whole dataset (the paper's way).
struct FlowErrorSums {
  std::int64_t count = 0;
  double epe_sum = 0;
  std::int64_t acc_strict = 0;   ///< ACC(0.05) hits
  std::int64_t acc_relaxed = 0;  ///< ACC(0.1) hits
  std::int64_t outliers = 0;

  void add(const FlowErrorSums& other);
  double epe() const;          ///< metres; 0 when empty
  double acc_strict_rate() const;
  double acc_relaxed_rate() const;
  double outlier_rate() const;
};

/// Per-point end-point errors ||predicted_i − truth_i||. Both [N,3]; throws
/// core::Error on a size mismatch.
std::vector<float> end_point_errors(const core::Points& predicted, const core::Points& truth);

/// Sums over the points with mask[i] != 0 (every point when mask is null).
FlowErrorSums flow_error_sums(const core::Points& predicted, const core::Points& truth,
                              const std::vector<std::uint8_t>* mask = nullptr);

}  // namespace sceneflow::metrics
