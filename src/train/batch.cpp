#include "sceneflow/train/batch.hpp"

#include <ATen/ATen.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <limits>
#include <mutex>
#include <numeric>
#include <unordered_map>

#include "sceneflow/core/error.hpp"
#include "sceneflow/data/features.hpp"
#include "sceneflow/registration/point_index.hpp"

namespace sceneflow::train {

namespace {

std::uint64_t splitmix(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

std::uint64_t mix(std::uint64_t a, std::uint64_t b, std::uint64_t c = 0) {
  return splitmix(splitmix(splitmix(a) ^ b) ^ c);
}

constexpr std::uint64_t kTrainStream = 0x747261696eULL;  // separate streams for training and validation
constexpr std::uint64_t kValStream = 0x76616cULL;

using Indices = std::vector<std::int64_t>;

Indices window_indices(std::int64_t start, std::int64_t n, std::int64_t size) {
  Indices out(static_cast<std::size_t>(n));
  for (std::int64_t i = 0; i < n; ++i) out[static_cast<std::size_t>(i)] = (start + i) % size;
  return out;
}

std::int64_t uniform_index(std::mt19937_64& rng, std::int64_t count) {
  return std::uniform_int_distribution<std::int64_t>(0, count - 1)(rng);
}

// Mean distance from (a subsample of) window1 to its nearest point of pos2[start:start+n].
double window_distance(const core::Points& window1, const core::Points& pos2, std::int64_t start, std::int64_t n) {
  double sum = 0;
  for (Eigen::Index i = 0; i < window1.rows(); ++i) {
    float best = std::numeric_limits<float>::max();
    for (std::int64_t j = start; j < start + n; ++j)
      best = std::min(best, (window1.row(i) - pos2.row(j)).squaredNorm());
    sum += std::sqrt(static_cast<double>(best));
  }
  return sum / static_cast<double>(std::max<Eigen::Index>(1, window1.rows()));
}

// The frame-2 window start whose points lie closest to the frame-1 window: a coarse scan over every start
// (stride n/4), then a refinement around the best (stride n/32). Deterministic; ties keep the lower start.
std::int64_t matched_window_start(const core::Points& pos1, std::int64_t start1, const core::Points& pos2,
                                  std::int64_t n) {
  const std::int64_t n2 = pos2.rows();
  if (n2 <= n) return 0;
  // 64 evenly spaced points of the frame-1 window are enough to score a candidate.
  const std::int64_t probes = std::min<std::int64_t>(64, n);
  core::Points window1(probes, 3);
  for (std::int64_t i = 0; i < probes; ++i) window1.row(i) = pos1.row(start1 + i * n / probes);
  std::int64_t best = 0;
  double best_distance = std::numeric_limits<double>::infinity();
  const auto scan = [&](std::int64_t from, std::int64_t to, std::int64_t stride) {
    for (std::int64_t s = std::max<std::int64_t>(0, from); s <= std::min(to, n2 - n); s += stride) {
      const double d = window_distance(window1, pos2, s, n);
      if (d < best_distance) {
        best_distance = d;
        best = s;
      }
    }
  };
  scan(0, n2 - n, std::max<std::int64_t>(1, n / 4));
  const std::int64_t coarse = best;
  scan(coarse - n / 4, coarse + n / 4, std::max<std::int64_t>(1, n / 32));
  return best;
}

// A random point whose flow is longer than min_m, or any point where none is.
std::int64_t moving_point_or_any(const core::Points& flow, double min_m, std::mt19937_64& rng) {
  const auto min2 = static_cast<float>(min_m * min_m);
  Indices moving;
  for (Eigen::Index i = 0; i < flow.rows(); ++i) {
    if (flow.row(i).squaredNorm() > min2) moving.push_back(i);
  }
  if (moving.empty()) return uniform_index(rng, flow.rows());
  return moving[static_cast<std::size_t>(uniform_index(rng, static_cast<std::int64_t>(moving.size())))];
}

// A random point whose mark is non-zero, or any point where none is.
std::int64_t marked_point_or_any(const std::vector<std::int32_t>& marks, std::mt19937_64& rng) {
  Indices marked;
  for (std::size_t i = 0; i < marks.size(); ++i) {
    if (marks[i] != 0) marked.push_back(static_cast<std::int64_t>(i));
  }
  if (marked.empty()) return uniform_index(rng, static_cast<std::int64_t>(marks.size()));
  return marked[static_cast<std::size_t>(uniform_index(rng, static_cast<std::int64_t>(marked.size())))];
}

void copy_points(const core::Points& points, float* dst) {
  std::memcpy(dst, points.data(), static_cast<std::size_t>(points.rows()) * 3 * sizeof(float));
}

}  // namespace

std::vector<std::int32_t> unexplained_points(const core::Points& pos1, const core::Points& pos2, double min_m,
                                             double max_range_m) {
  std::vector<std::int32_t> out(static_cast<std::size_t>(pos1.rows()), 0);
  if (pos2.rows() == 0) return out;
  const registration::PointIndex index(pos2);
  const double min2 = min_m * min_m, range2 = max_range_m * max_range_m;
  for (Eigen::Index i = 0; i < pos1.rows(); ++i) {
    const double r2 = static_cast<double>(pos1(i, 0)) * pos1(i, 0) + static_cast<double>(pos1(i, 1)) * pos1(i, 1);
    if (r2 > range2) continue;
    const float q[3] = {pos1(i, 0), pos1(i, 1), pos1(i, 2)};
    out[static_cast<std::size_t>(i)] = static_cast<double>(index.nearest(q).dist2) > min2 ? 1 : 0;
  }
  return out;
}

Example prepare_example(const core::FramePair& pair, const DataConfig& data, bool flip, std::mt19937_64& rng) {
  const core::Points* p1 = &pair.pos1;
  const core::Points* p2 = &pair.pos2;
  const bool colored = data.features == data::InputFeatures::kColor;
  const core::Points* c1 = colored ? &data::frame_colors(pair, 1) : nullptr;
  const core::Points* c2 = colored ? &data::frame_colors(pair, 2) : nullptr;
  if (flip) {
    if (pair.flow) throw core::Error("temporal flip of a labeled pair: its flow has no reverse-direction meaning");
    std::swap(p1, p2);
    std::swap(c1, c2);
  }
  const std::int64_t n = data.num_points, n1 = p1->rows(), n2 = p2->rows();
  if (n1 == 0 || n2 == 0) throw core::Error("cannot sample an empty frame");
  Indices idx1, idx2;
  switch (data.sampling) {
    case PointSampling::kWindow: {
      const std::int64_t m = std::min(n1, n2);
      std::int64_t start = 0;
      if (m > n) {
        start =
            data.window_start == WindowStart::kAligned ? n * uniform_index(rng, m / n) : uniform_index(rng, m - n + 1);
      }
      idx1 = window_indices(start, n, n1);
      const std::int64_t start2 =
          data.window_pairing == WindowPairing::kMatched && n1 >= n ? matched_window_start(*p1, start, *p2, n) : start;
      idx2 = window_indices(start2, n, n2);
      break;
    }
    case PointSampling::kRandom:
      idx1 = data::random_subsample(n1, n, rng);
      idx2 = data::random_subsample(n2, n, rng);
      break;
    case PointSampling::kFarthestPoint:
      idx1 = data::farthest_point_subsample(*p1, n, uniform_index(rng, n1));
      idx2 = data::farthest_point_subsample(*p2, n, uniform_index(rng, n2));
      break;
    case PointSampling::kPatch: {
      const bool on_moving = pair.flow && !flip && data.patch_moving_share > 0.0 &&
                             std::uniform_real_distribution<double>(0.0, 1.0)(rng) < data.patch_moving_share;
      const auto unexplained = pair.labels.find(kUnexplainedLabel);
      const bool on_unexplained = !pair.flow && !flip && data.patch_unexplained_share > 0.0 &&
                                  unexplained != pair.labels.end() &&
                                  std::uniform_real_distribution<double>(0.0, 1.0)(rng) < data.patch_unexplained_share;
      std::int64_t seed = 0;
      if (on_moving) {
        seed = moving_point_or_any(*pair.flow, data.patch_moving_min_m, rng);
      } else if (on_unexplained) {
        seed = marked_point_or_any(unexplained->second, rng);
      } else {
        seed = uniform_index(rng, n1);
      }
      const Eigen::Vector3f centre = p1->row(seed).transpose();
      idx1 = data::nearest_indices(*p1, centre, n);
      idx2 = data::nearest_indices(*p2, centre, n);
      break;
    }
  }
  Example out;
  out.flipped = flip;
  out.pos1 = core::select_rows(*p1, idx1);
  out.pos2 = core::select_rows(*p2, idx2);
  if (colored) {
    out.color1 = core::select_rows(*c1, idx1);
    out.color2 = core::select_rows(*c2, idx2);
  }
  if (pair.flow && !flip) {
    out.flow = core::select_rows(*pair.flow, idx1);
    const auto valid = pair.labels.find("valid");
    if (valid != pair.labels.end() && static_cast<std::int64_t>(valid->second.size()) == n1) {
      out.valid.reserve(idx1.size());
      for (const std::int64_t i : idx1) out.valid.push_back(valid->second[static_cast<std::size_t>(i)] != 0 ? 1 : 0);
    }
  }
  if (out.flow && data.label_warp_share > 0.0 &&
      std::uniform_real_distribution<double>(0.0, 1.0)(rng) < data.label_warp_share) {
    const auto a = static_cast<float>(std::uniform_real_distribution<double>(0.0, 1.0)(rng));
    out.pos1 += a * *out.flow;
    *out.flow *= 1.0F - a;
  }
  // Centred on the mean of the whole frame-1 cloud, as predict_flow does before its windows; a patch on its
  // own frame-1 mean, as the patch protocol does.
  const Eigen::Vector3f offset =
      data.sampling == PointSampling::kPatch ? -data::centroid(out.pos1) : -data::centroid(*p1);
  data::translate(out.pos1, offset);
  data::translate(out.pos2, offset);
  if (data.augment.enabled()) augment_example(out, data.augment, rng);
  return out;
}

void augment_example(Example& example, const AugmentConfig& augment, std::mt19937_64& rng) {
  constexpr double kPi = 3.14159265358979323846;
  const double theta =
      augment.rotate_z_deg > 0.0
          ? std::uniform_real_distribution<double>(-augment.rotate_z_deg, augment.rotate_z_deg)(rng) * kPi / 180.0
          : 0.0;
  const bool mirror = augment.mirror_prob > 0.0 && std::uniform_real_distribution<double>(0.0, 1.0)(rng) < augment.mirror_prob;
  const double scale = augment.scale_max > augment.scale_min
                           ? std::uniform_real_distribution<double>(augment.scale_min, augment.scale_max)(rng)
                           : augment.scale_min;
  Eigen::Matrix3f m = Eigen::AngleAxisf(static_cast<float>(theta), Eigen::Vector3f::UnitZ()).toRotationMatrix();
  if (mirror) m.row(1) *= -1.0F;
  m *= static_cast<float>(scale);
  // Row vectors: p' = p · mᵀ.
  const Eigen::Matrix3f mt = m.transpose();
  example.pos1 = example.pos1 * mt;
  example.pos2 = example.pos2 * mt;
  if (example.flow) *example.flow = *example.flow * mt;
}

std::vector<SlotPlan> training_plan(std::int64_t step, std::int64_t batch_size, const PairDataset& dataset,
                                    std::uint64_t seed, const ObjectiveConfig& objective) {
  const std::int64_t size = dataset.size();
  if (size == 0) throw core::Error("training plan: the dataset is empty");
  std::vector<SlotPlan> plan(static_cast<std::size_t>(batch_size));
  std::int64_t cached_epoch = -1;
  Indices order;
  for (std::int64_t slot = 0; slot < batch_size; ++slot) {
    const std::int64_t position = (step - 1) * batch_size + slot;
    const std::int64_t epoch = position / size;
    if (epoch != cached_epoch) {
      order.resize(static_cast<std::size_t>(size));
      std::iota(order.begin(), order.end(), 0);
      std::mt19937_64 shuffle_rng(mix(seed, kTrainStream, static_cast<std::uint64_t>(epoch)));
      std::shuffle(order.begin(), order.end(), shuffle_rng);
      cached_epoch = epoch;
    }
    SlotPlan& p = plan[static_cast<std::size_t>(slot)];
    p.item = order[static_cast<std::size_t>(position % size)];
    p.seed = mix(seed ^ kTrainStream, static_cast<std::uint64_t>(step), static_cast<std::uint64_t>(slot));
    p.may_flip = objective.type != ObjectiveType::kSupervised && !dataset.entry(p.item).labeled;
  }
  return plan;
}

std::vector<SlotPlan> validation_plan(std::int64_t index, std::int64_t batch_size, std::int64_t count,
                                      std::uint64_t seed) {
  std::vector<SlotPlan> plan;
  for (std::int64_t item = index * batch_size; item < std::min(count, (index + 1) * batch_size); ++item) {
    plan.push_back({item, mix(seed ^ kValStream, static_cast<std::uint64_t>(item)), false});
  }
  return plan;
}

BatchShard shard_of(const std::vector<SlotPlan>& plan, const PairDataset& dataset, std::int64_t begin,
                    std::int64_t end) {
  const auto size = static_cast<std::int64_t>(plan.size());
  if (begin < 0 || end > size || begin >= end) {
    throw core::Error("batch shard [" + std::to_string(begin) + ", " + std::to_string(end) + ") outside a batch of " +
                      std::to_string(size));
  }
  BatchShard shard;
  std::int64_t labeled = 0, local_labeled = 0;
  for (std::int64_t s = 0; s < size; ++s) {
    const bool l = dataset.entry(plan[static_cast<std::size_t>(s)].item).labeled;
    labeled += l;
    if (s >= begin && s < end) {
      local_labeled += l;
      shard.slots.push_back(plan[static_cast<std::size_t>(s)]);
    }
  }
  shard.slot_share = static_cast<double>(end - begin) / static_cast<double>(size);
  shard.labeled_share = labeled > 0 ? static_cast<double>(local_labeled) / static_cast<double>(labeled) : 0.0;
  shard.global_labeled = labeled > 0;
  return shard;
}

struct ExampleSource::Cache {
  std::mutex mutex;
  std::unordered_map<std::int64_t, std::shared_ptr<const core::FramePair>> pairs;
};

ExampleSource::ExampleSource(PairDataset dataset, DataConfig data, double flip_prob)
    : dataset_(std::move(dataset)), data_(std::move(data)), flip_prob_(flip_prob), cache_(std::make_unique<Cache>()) {}

ExampleSource::~ExampleSource() = default;

std::shared_ptr<const core::FramePair> ExampleSource::pair(std::int64_t item) const {
  {
    std::lock_guard<std::mutex> lock(cache_->mutex);
    const auto it = cache_->pairs.find(item);
    if (it != cache_->pairs.end()) return it->second;
  }
  const std::string name = dataset_.describe(item);
  core::FramePair prepared = compensate_for_training(
      crop_for_training(remove_ground_for_training(dataset_.read(item, data_.drop_non_finite), data_.ground, name),
                        data_.crop_fov_deg, name),
      data_.ego_motion, name, data_.icp_voxel);
  if (data_.patch_unexplained_share > 0.0 && !prepared.flow) {
    prepared.labels[kUnexplainedLabel] = unexplained_points(prepared.pos1, prepared.pos2, data_.patch_unexplained_min_m,
                                                            data_.patch_unexplained_max_range_m);
  }
  auto pair = std::make_shared<const core::FramePair>(std::move(prepared));
  std::lock_guard<std::mutex> lock(cache_->mutex);
  if (static_cast<std::int64_t>(cache_->pairs.size()) < data_.cache_size) cache_->pairs.emplace(item, pair);
  return pair;
}

Batch ExampleSource::batch(const std::vector<SlotPlan>& plan, std::int64_t step) const {
  const auto started = std::chrono::steady_clock::now();
  const auto b = static_cast<std::int64_t>(plan.size());
  const std::int64_t n = data_.num_points;
  if (b == 0) throw core::Error("empty batch plan");
  Batch batch;
  batch.step = step;
  batch.pos1 = at::empty({b, n, 3}, at::kFloat);
  batch.pos2 = at::empty({b, n, 3}, at::kFloat);
  batch.labeled = at::zeros({b}, at::kBool);
  if (data_.features == data::InputFeatures::kColor) {
    batch.color1 = at::empty({b, n, 3}, at::kFloat);
    batch.color2 = at::empty({b, n, 3}, at::kFloat);
  }
  std::vector<std::optional<core::Points>> flows(static_cast<std::size_t>(b));
  bool any_labeled = false;
  for (std::int64_t s = 0; s < b; ++s) {
    const SlotPlan& slot = plan[static_cast<std::size_t>(s)];
    std::mt19937_64 rng(slot.seed);
    const bool flip = slot.may_flip && std::uniform_real_distribution<double>(0.0, 1.0)(rng) < flip_prob_;
    const std::shared_ptr<const core::FramePair> pair = this->pair(slot.item);
    Example example;
    try {
      example = prepare_example(*pair, data_, flip, rng);
    } catch (const core::FileError&) {
      throw;
    } catch (const core::Error& e) {
      throw core::FileError(dataset_.describe(slot.item), e.what());
    }
    copy_points(example.pos1, batch.pos1.data_ptr<float>() + s * n * 3);
    copy_points(example.pos2, batch.pos2.data_ptr<float>() + s * n * 3);
    if (example.color1) {
      copy_points(*example.color1, batch.color1.data_ptr<float>() + s * n * 3);
      copy_points(*example.color2, batch.color2.data_ptr<float>() + s * n * 3);
    }
    batch.items.push_back(slot.item);
    batch.flipped.push_back(flip ? 1 : 0);
    if (!example.valid.empty()) {
      if (!batch.valid.defined()) batch.valid = at::ones({b, n}, at::kBool);
      bool* valid = batch.valid.data_ptr<bool>() + s * n;
      for (std::int64_t i = 0; i < n; ++i) valid[i] = example.valid[static_cast<std::size_t>(i)] != 0;
    }
    if (example.flow) {
      any_labeled = true;
      batch.labeled[s] = true;
      flows[static_cast<std::size_t>(s)] = std::move(example.flow);
    }
  }
  batch.global_labeled = any_labeled;
  if (any_labeled) {
    batch.flow = at::zeros({b, n, 3}, at::kFloat);
    for (std::int64_t s = 0; s < b; ++s) {
      if (flows[static_cast<std::size_t>(s)])
        copy_points(*flows[static_cast<std::size_t>(s)], batch.flow.data_ptr<float>() + s * n * 3);
    }
  }
  batch.prepare_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  return batch;
}

}  // namespace sceneflow::train
