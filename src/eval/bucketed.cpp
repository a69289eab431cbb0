#include "sceneflow/eval/bucketed.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "sceneflow/core/error.hpp"
#include "sceneflow/eval/moving_points.hpp"

namespace sceneflow::eval {

namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr std::array<MetaClass, 4> kForeground = {MetaClass::kCar, MetaClass::kOtherVehicles,
                                                  MetaClass::kPedestrian, MetaClass::kWheeledVru};

void add_cell(BucketCell& to, const BucketCell& from) {
  to.count += from.count;
  to.error_sum += from.error_sum;
  to.speed_sum += from.speed_sum;
}

nlohmann::json number_or_null(double v) { return std::isnan(v) ? nlohmann::json() : nlohmann::json(v); }

double nan_mean(const std::vector<double>& values) {
  double sum = 0;
  int n = 0;
  for (double v : values) {
    if (std::isnan(v)) continue;
    sum += v;
    ++n;
  }
  return n > 0 ? sum / n : kNan;
}

}  // namespace

std::vector<double> BucketedOptions::edges() const {
  if (!(bucket_width > 0) || !(max_speed >= bucket_width)) {
    throw core::Error("bucketed EPE: the bucket width must be > 0 and at most the largest speed");
  }
  // Computed as k·max/n (numpy's linspace) rather than by repeated addition, so that 2.0 is an edge exactly.
  const auto n = static_cast<int>(std::lround(max_speed / bucket_width));
  std::vector<double> e(static_cast<std::size_t>(n) + 1);
  for (int k = 0; k <= n; ++k) e[static_cast<std::size_t>(k)] = max_speed * k / n;
  return e;
}

BucketedSums::BucketedSums(std::size_t buckets) {
  for (auto& row : cells) row.assign(buckets, BucketCell{});
}

void BucketedSums::add(const BucketedSums& other) {
  for (std::size_t c = 0; c < kMetaClassCount; ++c) {
    if (cells[c].empty()) cells[c].assign(other.cells[c].size(), BucketCell{});
    if (other.cells[c].size() != cells[c].size()) throw core::Error("bucketed EPE: sums with different buckets");
    for (std::size_t b = 0; b < cells[c].size(); ++b) add_cell(cells[c][b], other.cells[c][b]);
    for (int d = 0; d < 2; ++d) add_cell(three_way[c][static_cast<std::size_t>(d)], other.three_way[c][static_cast<std::size_t>(d)]);
  }
}

double BucketedSums::static_epe(MetaClass c) const {
  const auto& row = cells[static_cast<std::size_t>(c)];
  if (row.empty() || row[0].count == 0) return kNan;
  return row[0].error_sum / static_cast<double>(row[0].count);
}

double BucketedSums::dynamic_normalized(MetaClass c) const {
  const auto& row = cells[static_cast<std::size_t>(c)];
  std::vector<double> ratios;
  for (std::size_t b = 1; b < row.size(); ++b) {
    // The mean error over the mean speed (the counts cancel); a bucket above the first has speeds > 0.
    if (row[b].count > 0) ratios.push_back(row[b].error_sum / row[b].speed_sum);
  }
  return nan_mean(ratios);
}

double BucketedSums::mean_dynamic() const {
  std::vector<double> v;
  for (MetaClass c : kForeground) v.push_back(dynamic_normalized(c));
  return nan_mean(v);
}

double BucketedSums::mean_static() const {
  std::vector<double> v;
  for (MetaClass c : kMetaClasses) v.push_back(static_epe(c));
  return nan_mean(v);
}

std::int64_t BucketedSums::points(MetaClass c) const {
  std::int64_t n = 0;
  for (const BucketCell& cell : cells[static_cast<std::size_t>(c)]) n += cell.count;
  return n;
}

std::int64_t BucketedSums::dynamic_points(MetaClass c) const {
  const auto& row = cells[static_cast<std::size_t>(c)];
  return row.empty() ? 0 : points(c) - row[0].count;
}

double BucketedSums::three_way_epe(MetaClass c, bool dynamic) const {
  const BucketCell& cell = three_way[static_cast<std::size_t>(c)][dynamic ? 1 : 0];
  return cell.count > 0 ? cell.error_sum / static_cast<double>(cell.count) : kNan;
}

nlohmann::json BucketedSums::to_json() const {
  nlohmann::json classes = nlohmann::json::object();
  for (MetaClass c : kMetaClasses) {
    nlohmann::json buckets = nlohmann::json::array();
    for (const BucketCell& cell : cells[static_cast<std::size_t>(c)]) {
      buckets.push_back({cell.count, cell.error_sum, cell.speed_sum});
    }
    classes[to_string(c)] = {{"points", points(c)},
                             {"dynamic_points", dynamic_points(c)},
                             {"static_epe", number_or_null(static_epe(c))},
                             {"dynamic_normalized_epe", number_or_null(dynamic_normalized(c))},
                             {"three_way_static_epe", number_or_null(three_way_epe(c, false))},
                             {"three_way_dynamic_epe", number_or_null(three_way_epe(c, true))},
                             {"buckets_count_error_speed", buckets}};
  }
  return {{"mean_dynamic_normalized_epe", number_or_null(mean_dynamic())},
          {"mean_static_epe", number_or_null(mean_static())},
          {"classes", classes}};
}

std::optional<BucketedSums> bucketed_sums(const core::FramePair& pair, const core::Points& flow,
                                          const std::vector<std::uint8_t>& scored, const BucketedOptions& options) {
  const auto n = static_cast<std::size_t>(pair.pos1.rows());
  if (!pair.flow || flow.rows() != pair.pos1.rows() || scored.size() != n) return std::nullopt;
  const std::vector<std::int8_t> classes = meta_classes(pair);
  if (classes.empty()) return std::nullopt;
  const std::optional<registration::RigidMotion> ego = scoring_ego_motion(pair, scored, options.fit_threshold);
  if (!ego) return std::nullopt;

  const std::vector<double> edges = options.edges();
  const std::size_t buckets = edges.size();  // edges.size() − 1 closed buckets and one open one
  const double dt = pair.dt && *pair.dt > 0 ? *pair.dt : options.default_dt;
  const double scale = 0.1 / dt;
  const core::Points ego_moved = static_positions(pair, *ego);
  const core::Points& truth = *pair.flow;
  BucketedSums sums(buckets);
  for (std::size_t i = 0; i < n; ++i) {
    if (!scored[i] || classes[i] < 0) continue;
    const auto r = static_cast<Eigen::Index>(i);
    if (!(std::abs(pair.pos1(r, 0)) < options.range && std::abs(pair.pos1(r, 1)) < options.range)) continue;
    const double speed = scale * (pair.pos1.row(r) + truth.row(r) - ego_moved.row(r)).cast<double>().norm();
    const double error = scale * (flow.row(r) - truth.row(r)).cast<double>().norm();
    // Bucket k holds [edges[k], edges[k+1]); the last, [edges.back(), inf).
    const auto k = static_cast<std::size_t>(std::upper_bound(edges.begin(), edges.end(), speed) - edges.begin()) - 1;
    const auto c = static_cast<std::size_t>(classes[i]);
    for (BucketCell* cell : {&sums.cells[c][k], &sums.three_way[c][speed >= options.dynamic_speed ? 1 : 0]}) {
      ++cell->count;
      cell->error_sum += error;
      cell->speed_sum += speed;
    }
  }
  return sums;
}

}  // namespace sceneflow::eval
