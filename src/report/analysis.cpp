#include "sceneflow/report/analysis.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <nanoflann.hpp>

#include "sceneflow/core/error.hpp"

namespace sceneflow::report {

namespace {
void check_edges(const std::vector<double>& edges) {
  if (edges.size() < 2) throw core::Error("binning: need at least two edges");
  for (std::size_t i = 1; i < edges.size(); ++i) {
    if (!(edges[i] > edges[i - 1])) throw core::Error("binning: edges must be strictly increasing");
  }
}

// Bin of v, or -1 outside [edges.front(), edges.back()].
long bin_of(double v, const std::vector<double>& edges) {
  if (!std::isfinite(v) || v < edges.front() || v > edges.back()) return -1;
  const auto it = std::upper_bound(edges.begin(), edges.end(), v);
  const long k = static_cast<long>(it - edges.begin()) - 1;
  return std::min<long>(k, static_cast<long>(edges.size()) - 2);
}

// nanoflann adaptor over the rows of a core::Points.
struct PointsAdaptor {
  const core::Points& points;
  std::size_t kdtree_get_point_count() const { return static_cast<std::size_t>(points.rows()); }
  float kdtree_get_pt(std::size_t i, std::size_t d) const { return points(static_cast<Eigen::Index>(i), d); }
  template <class Box>
  bool kdtree_get_bbox(Box&) const {
    return false;
  }
};
}  // namespace

std::vector<double> linear_edges(double lo, double hi, int n) {
  if (n < 1 || !(hi > lo)) throw core::Error("binning: need n >= 1 and hi > lo");
  std::vector<double> e(static_cast<std::size_t>(n) + 1);
  for (int i = 0; i <= n; ++i) e[static_cast<std::size_t>(i)] = lo + (hi - lo) * i / n;
  return e;
}

std::vector<double> log_edges(double lo, double hi, int n) {
  if (n < 1 || !(lo > 0) || !(hi > lo)) throw core::Error("binning: log bins need n >= 1 and 0 < lo < hi");
  std::vector<double> e(static_cast<std::size_t>(n) + 1);
  for (int i = 0; i <= n; ++i) e[static_cast<std::size_t>(i)] = lo * std::pow(hi / lo, static_cast<double>(i) / n);
  return e;
}

BinnedMean binned_mean(const std::vector<float>& x, const std::vector<float>& y, const std::vector<double>& edges,
                       bool geometric_centres) {
  if (x.size() != y.size()) throw core::Error("binning: x and y sizes differ");
  check_edges(edges);
  const std::size_t n = edges.size() - 1;
  std::vector<double> sum(n, 0), sum2(n, 0);
  BinnedMean out;
  out.edges = edges;
  out.count.assign(n, 0);
  for (std::size_t i = 0; i < x.size(); ++i) {
    const long k = bin_of(x[i], edges);
    if (k < 0 || !std::isfinite(y[i])) continue;
    sum[static_cast<std::size_t>(k)] += y[i];
    sum2[static_cast<std::size_t>(k)] += static_cast<double>(y[i]) * y[i];
    ++out.count[static_cast<std::size_t>(k)];
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (std::size_t k = 0; k < n; ++k) {
    out.centres.push_back(geometric_centres ? std::sqrt(edges[k] * edges[k + 1]) : 0.5 * (edges[k] + edges[k + 1]));
    const auto c = static_cast<double>(out.count[k]);
    if (c == 0) {
      out.mean.push_back(nan);
      out.low.push_back(nan);
      out.high.push_back(nan);
      continue;
    }
    const double m = sum[k] / c;
    out.mean.push_back(m);
    if (c < 2) {
      out.low.push_back(nan);
      out.high.push_back(nan);
      continue;
    }
    const double var = std::max(0.0, (sum2[k] - c * m * m) / (c - 1));
    const double half = 1.96 * std::sqrt(var / c);
    out.low.push_back(m - half);
    out.high.push_back(m + half);
  }
  return out;
}

std::vector<double> histogram_shares(const std::vector<float>& values, const std::vector<double>& edges) {
  check_edges(edges);
  std::vector<double> counts(edges.size() - 1, 0);
  double total = 0;
  for (float v : values) {
    const long k = bin_of(v, edges);
    if (k < 0) continue;
    counts[static_cast<std::size_t>(k)] += 1;
    total += 1;
  }
  if (total > 0) {
    for (double& c : counts) c /= total;
  }
  return counts;
}

std::vector<float> local_density(const core::Points& points, float radius) {
  if (!(radius > 0)) throw core::Error("local density: radius must be positive");
  std::vector<float> density(static_cast<std::size_t>(points.rows()), 0.f);
  if (points.rows() == 0) return density;
  const PointsAdaptor adaptor{points};
  using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, PointsAdaptor>, PointsAdaptor, 3>;
  Tree tree(3, adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(16));
  tree.buildIndex();
  const double volume = 4.0 / 3.0 * M_PI * std::pow(static_cast<double>(radius), 3);
  std::vector<std::pair<std::uint32_t, float>> matches;
  nanoflann::SearchParams params;
  params.sorted = false;
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    const float query[3] = {points(i, 0), points(i, 1), points(i, 2)};
    const std::size_t found = tree.radiusSearch(query, radius * radius, matches, params);
    density[static_cast<std::size_t>(i)] = static_cast<float>((static_cast<double>(found) - 1.0) / volume);
  }
  return density;
}

double quantile(std::vector<float> values, double q) {
  values.erase(std::remove_if(values.begin(), values.end(), [](float v) { return !std::isfinite(v); }), values.end());
  if (values.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(values.begin(), values.end());
  const double pos = std::clamp(q, 0.0, 1.0) * static_cast<double>(values.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const auto hi = std::min(lo + 1, values.size() - 1);
  return values[lo] + (pos - static_cast<double>(lo)) * (values[hi] - values[lo]);
}

SeedStatistics seed_statistics(const std::vector<double>& values) {
  SeedStatistics s;
  double sum = 0.0;
  for (double v : values) {
    if (!std::isfinite(v)) continue;
    sum += v;
    ++s.n;
  }
  if (s.n == 0) return s;
  s.mean = sum / s.n;
  if (s.n < 2) return s;
  double squares = 0.0;
  for (double v : values) {
    if (std::isfinite(v)) squares += (v - s.mean) * (v - s.mean);
  }
  s.standard_error = std::sqrt(squares / (s.n - 1) / s.n);
  return s;
}

Comparison compare_seed_means(const SeedStatistics& a, const SeedStatistics& b, double fallback_standard_error) {
  Comparison c;
  double se = std::max(a.n > 1 ? a.standard_error : 0.0, b.n > 1 ? b.standard_error : 0.0);
  if (a.n < 2 && b.n < 2) {
    se = fallback_standard_error;
    c.used_fallback = fallback_standard_error > 0.0;
  }
  c.margin = 2.0 * se;
  if (a.n == 0 || b.n == 0) return c;
  if (a.mean < b.mean - c.margin) {
    c.difference = Difference::kLower;
  } else if (a.mean > b.mean + c.margin) {
    c.difference = Difference::kHigher;
  }
  return c;
}

}  // namespace sceneflow::report
