#pragma once
/// The paper's analyses of per-point errors: EPE binned by ground-truth flow
/// magnitude (Fig. 4) and by local point density (supplementary), with 95%
/// confidence intervals, and the error distribution on log-spaced bins.

#include <cmath>
#include <cstdint>
#include <vector>

#include "sceneflow/core/point_cloud.hpp"

namespace sceneflow::report {

/// Mean of y per bin of x, with a 95% confidence interval of the mean
/// (normal approximation, mean ± 1.96·s/√n; no interval below 2 samples).
struct BinnedMean {
  std::vector<double> edges;    ///< n + 1 bin edges
  std::vector<double> centres;  ///< n bin centres (geometric for log bins)
  std::vector<double> mean;     ///< NaN for empty bins
  std::vector<double> low, high;
  std::vector<std::int64_t> count;
};

/// Bins samples (x_i, y_i) by x into [edges[k], edges[k+1]) (the last bin
/// includes its upper edge). Samples outside every bin are ignored. Throws
/// core::Error when sizes differ or edges are not increasing.
BinnedMean binned_mean(const std::vector<float>& x, const std::vector<float>& y, const std::vector<double>& edges,
                       bool geometric_centres = false);

/// n + 1 edges from lo to hi, evenly spaced or log-spaced (lo > 0 then).
std::vector<double> linear_edges(double lo, double hi, int n);
std::vector<double> log_edges(double lo, double hi, int n);

/// Share of the samples in each bin (sums to 1 over samples inside the bins).
std::vector<double> histogram_shares(const std::vector<float>& values, const std::vector<double>& edges);

/// For every point, the number of other points of the same cloud within
/// `radius` metres, as a density in points per cubic metre
/// (count / (4/3·π·radius³)), as in the paper's supplementary analysis.
std::vector<float> local_density(const core::Points& points, float radius = 0.1f);

/// The q-quantile (0..1, linear interpolation) of the values; NaN when empty.
double quantile(std::vector<float> values, double q);

/// A metric over training seeds: the mean and the standard error of the mean (sample standard deviation / √n;
/// 0 below two seeds). Non-finite values are skipped.
struct SeedStatistics {
  double mean = std::nan("");
  double standard_error = 0.0;
  int n = 0;
};
SeedStatistics seed_statistics(const std::vector<double>& values);

/// How two seed means compare: a difference is clear only when the gap exceeds twice the larger standard
/// error of the two. When neither side has two seeds, `fallback_standard_error` (e.g. the largest standard
/// error of a table with seeds) stands in; with no noise estimate at all every gap counts as clear.
enum class Difference { kLower, kHigher, kNoClearDifference };
struct Comparison {
  Difference difference = Difference::kNoClearDifference;
  double margin = 0.0;         ///< the gap a clear difference must exceed
  bool used_fallback = false;  ///< margin from `fallback_standard_error`
};
Comparison compare_seed_means(const SeedStatistics& a, const SeedStatistics& b, double fallback_standard_error = 0.0);

}  // namespace sceneflow::report
