#include "sceneflow/registration/subsample.hpp"

#include <algorithm>
#include <numeric>
#include <random>

namespace sceneflow::registration {

std::vector<std::int64_t> subsample_rows(std::int64_t n, std::int64_t max, std::uint64_t seed) {
  std::vector<std::int64_t> rows(static_cast<std::size_t>(std::max<std::int64_t>(0, n)));
  std::iota(rows.begin(), rows.end(), 0);
  if (max <= 0 || n <= max) return rows;
  // A partial Fisher-Yates shuffle: the first `max` slots end up a uniform draw without replacement.
  std::mt19937_64 rng(seed);
  for (std::int64_t i = 0; i < max; ++i) {
    std::uniform_int_distribution<std::int64_t> pick(i, n - 1);
    std::swap(rows[static_cast<std::size_t>(i)], rows[static_cast<std::size_t>(pick(rng))]);
  }
  rows.resize(static_cast<std::size_t>(max));
  std::sort(rows.begin(), rows.end());
  return rows;
}

core::Points subsample(const core::Points& points, std::int64_t max, std::uint64_t seed) {
  if (max <= 0 || points.rows() <= max) return points;
  return core::select_rows(points, subsample_rows(points.rows(), max, seed));
}

}  // namespace sceneflow::registration
