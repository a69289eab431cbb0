#include "sceneflow/eval/sweep_statistics.hpp"

#include <algorithm>
#include <cmath>

#include "sceneflow/core/error.hpp"
#include "sceneflow/data/transforms.hpp"
#include "sceneflow/registration/point_index.hpp"

namespace sceneflow::eval {

namespace {

std::size_t range_band(double range) {
  std::size_t band = 0;
  while (band < SweepStatistics::kRangeEdges.size() && range >= SweepStatistics::kRangeEdges[band]) ++band;
  return band;
}

double median(std::vector<float> values) {
  if (values.empty()) return 0.0;
  const auto mid = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), mid, values.end());
  return *mid;
}

}  // namespace

SweepStatisticsAccumulator::SweepStatisticsAccumulator(std::int64_t spacing_stride) : stride_(spacing_stride) {
  if (stride_ < 1) throw core::Error("sweep statistics: the spacing stride must be >= 1");
}

void SweepStatisticsAccumulator::add(const core::Points& sweep) {
  ++sweeps_;
  const Eigen::Index n = sweep.rows();
  if (n == 0) return;
  points_ += n;
  data::GroundRemovalOptions ground;
  ground.method = data::GroundRemoval::kRansac;
  const data::Indices keep = data::non_ground(sweep, ground);
  ground_ += n - static_cast<std::int64_t>(keep.size());
  constexpr double kDeg = 3.14159265358979323846 / 180.0;
  for (Eigen::Index i = 0; i < n; ++i) {
    const double range = std::hypot(static_cast<double>(sweep(i, 0)), static_cast<double>(sweep(i, 1)));
    ++range_[range_band(range)];
    const double elevation = std::atan2(static_cast<double>(sweep(i, 2)), range);
    ++elevation_[elevation > 0 ? 0 : (elevation >= -10 * kDeg ? 1 : 2)];
  }
  const core::Points above = core::select_rows(sweep, keep);
  if (above.rows() < 2) return;
  const registration::PointIndex index(above);
  std::vector<std::int64_t> near;
  for (Eigen::Index i = 0; i < above.rows(); i += stride_) {
    const std::size_t band = range_band(std::hypot(static_cast<double>(above(i, 0)), static_cast<double>(above(i, 1))));
    if (band >= spacing_.size()) continue;
    index.nearest(above.row(i).data(), 2, near);  // the point itself, then its nearest neighbour
    if (near.size() < 2) continue;
    spacing_[band].push_back((above.row(near[1]) - above.row(i)).norm());
  }
}

SweepStatistics SweepStatisticsAccumulator::result() const {
  SweepStatistics s;
  s.sweeps = sweeps_;
  if (sweeps_ == 0) return s;
  s.points = static_cast<double>(points_) / static_cast<double>(sweeps_);
  const double total = std::max<double>(1.0, static_cast<double>(points_));
  for (std::size_t b = 0; b < range_.size(); ++b) s.range_share[b] = static_cast<double>(range_[b]) / total;
  for (std::size_t b = 0; b < elevation_.size(); ++b) s.elevation_share[b] = static_cast<double>(elevation_[b]) / total;
  s.ground_share = static_cast<double>(ground_) / total;
  for (std::size_t b = 0; b < spacing_.size(); ++b) s.spacing_median[b] = median(spacing_[b]);
  return s;
}

}  // namespace sceneflow::eval
