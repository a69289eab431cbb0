#include "sceneflow/metrics/flow_metrics.hpp"

#include <string>

#include "sceneflow/core/error.hpp"

namespace sceneflow::metrics {

namespace {
double rate(std::int64_t hits, std::int64_t count) { return count > 0 ? static_cast<double>(hits) / count : 0.0; }

void check_sizes(const core::Points& predicted, const core::Points& truth) {
  if (predicted.rows() != truth.rows()) {
    throw core::Error("flow metrics: " + std::to_string(predicted.rows()) + " predicted flows for " +
                      std::to_string(truth.rows()) + " ground-truth flows");
  }
}
}  // namespace

void FlowErrorSums::add(const FlowErrorSums& other) {
  count += other.count;
  epe_sum += other.epe_sum;
  acc_strict += other.acc_strict;
  acc_relaxed += other.acc_relaxed;
  outliers += other.outliers;
}

double FlowErrorSums::epe() const { return count > 0 ? epe_sum / static_cast<double>(count) : 0.0; }
double FlowErrorSums::acc_strict_rate() const { return rate(acc_strict, count); }
double FlowErrorSums::acc_relaxed_rate() const { return rate(acc_relaxed, count); }
double FlowErrorSums::outlier_rate() const { return rate(outliers, count); }

std::vector<float> end_point_errors(const core::Points& predicted, const core::Points& truth) {
  check_sizes(predicted, truth);
  std::vector<float> errors(static_cast<std::size_t>(truth.rows()));
  for (Eigen::Index i = 0; i < truth.rows(); ++i) {
    errors[static_cast<std::size_t>(i)] = (predicted.row(i) - truth.row(i)).norm();
  }
  return errors;
}

FlowErrorSums flow_error_sums(const core::Points& predicted, const core::Points& truth,
                              const std::vector<std::uint8_t>* mask) {
  check_sizes(predicted, truth);
  if (mask != nullptr && static_cast<Eigen::Index>(mask->size()) != truth.rows()) {
    throw core::Error("flow metrics: mask has " + std::to_string(mask->size()) + " entries for " +
                      std::to_string(truth.rows()) + " points");
  }
  FlowErrorSums sums;
  for (Eigen::Index i = 0; i < truth.rows(); ++i) {
    if (mask != nullptr && (*mask)[static_cast<std::size_t>(i)] == 0) continue;
    const double e = (predicted.row(i).cast<double>() - truth.row(i).cast<double>()).norm();
    const double r = e / (truth.row(i).cast<double>().norm() + 1e-10);
    ++sums.count;
    sums.epe_sum += e;
    if (e < 0.05 || r < 0.05) ++sums.acc_strict;
    if (e < 0.1 || r < 0.1) ++sums.acc_relaxed;
    if (e > 0.3 || r > 0.1) ++sums.outliers;
  }
  return sums;
}

}  // namespace sceneflow::metrics
