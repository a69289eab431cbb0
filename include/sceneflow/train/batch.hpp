#pragma once
/// Turning pairs into network inputs: ground removal, temporal flip, sampling N points per frame, centring,
/// batching; and the seeded plan that says which pair and which random draws each batch slot gets.

#include <ATen/core/Tensor.h>

#include <cstdint>
#include <memory>
#include <optional>
#include <random>
#include <vector>

#include "sceneflow/core/point_cloud.hpp"
#include "sceneflow/train/pair_dataset.hpp"
#include "sceneflow/train/train_config.hpp"

namespace sceneflow::train {

/// One prepared pair: N points per frame, both frames centred on the mean of the whole (ground-free) pos1.
struct Example {
  core::Points pos1;                 ///< [N,3]
  core::Points pos2;                 ///< [N,3]
  std::optional<core::Points> flow;  ///< [N,3] ground truth of the pos1 points, when labeled
  /// [N] 1 where that ground truth can be learned: the pair's "valid" label (0 for a FlyingThings3D point
  /// occluded or out of view in frame 2), when labeled and the pair has one (else empty: every point)
  std::vector<std::uint8_t> valid;
  /// [N,3] colours of the pos1 / pos2 points, with DataConfig::features color (else empty)
  std::optional<core::Points> color1, color2;
  bool flipped = false;              ///< presented as (Y, X)
};

/// Samples and centres a ground-free pair (see DataConfig: window / random / fps). With `flip` the frames
/// are swapped first (the pair must then be unlabeled). Every random draw comes from `rng`.
/// Clouds with fewer than N points are padded by repeating indices cyclically (window) or as
/// data::random_subsample / farthest_point_subsample pad. With data.features color the colours follow their
/// points (core::Error when the pair has none).
/// The frame-1 label ExampleSource adds to an unlabeled pair for data.patch_unexplained_share: 1 on the points
/// unexplained_points() marks.
inline constexpr const char* kUnexplainedLabel = "unexplained";

/// 1 for each point of `pos1` [N,3] farther than `min_m` from its nearest point of `pos2` and within
/// `max_range_m` of the sensor horizontally, else 0.
std::vector<std::int32_t> unexplained_points(const core::Points& pos1, const core::Points& pos2, double min_m,
                                             double max_range_m);

/// With data.augment enabled, the centred example is then passed through augment_example().
Example prepare_example(const core::FramePair& pair, const DataConfig& data, bool flip, std::mt19937_64& rng);

/// Applies one random similarity of `augment` (see AugmentConfig) to both frames and the flow of `example`.
/// The draws, in order: the angle (when rotate_z_deg > 0), the mirror (mirror_prob > 0), the scale (a range).
void augment_example(Example& example, const AugmentConfig& augment, std::mt19937_64& rng);

/// What one batch slot holds: a pair, the seed of its random draws and whether it may be flipped.
struct SlotPlan {
  std::int64_t item = 0;
  std::uint64_t seed = 0;
  bool may_flip = false;
};

/// The slots of training step `step` (1-based): pairs in the order of a seeded permutation per epoch
/// (epoch e = ((step-1)·B + slot) / size), per-slot seeds derived from (seed, step, slot). A pure function
/// of its arguments, so a resumed run draws exactly what an uninterrupted one does, whatever the timing.
std::vector<SlotPlan> training_plan(std::int64_t step, std::int64_t batch_size, const PairDataset& dataset,
                                    std::uint64_t seed, const ObjectiveConfig& objective);

/// Validation batch `index` of a pass over the first `count` validation pairs: fixed seeds, no flip.
std::vector<SlotPlan> validation_plan(std::int64_t index, std::int64_t batch_size, std::int64_t count,
                                      std::uint64_t seed);

/// A batch as the network takes it.
struct Batch {
  std::int64_t step = 0;
  at::Tensor pos1;     ///< [B,N,3] float32
  at::Tensor pos2;     ///< [B,N,3] float32
  at::Tensor flow;     ///< [B,N,3] float32 (zeros for unlabeled slots), undefined when no slot is labeled
  at::Tensor labeled;  ///< [B] bool
  /// [B,N] bool: the points whose ground truth the supervised loss and the validation metrics use (the
  /// examples' valid masks; every point of a slot without one). Undefined when no example has a mask.
  at::Tensor valid;
  /// [B,N,3] float32 colours of the pos1 / pos2 points, with DataConfig::features color; undefined (zeros) otherwise
  at::Tensor color1, color2;
  std::vector<std::int64_t> items;
  std::vector<std::uint8_t> flipped;
  double prepare_seconds = 0;  ///< wall time spent preparing this batch
  /// This batch's part of a data-parallel step's global batch (both 1 in a single process): the fraction of the
  /// global batch's slots it holds, and of its labeled slots (0 when it holds none). The losses are scaled by
  /// them, so that the ranks' losses (and gradients) sum to those of the global batch.
  double slot_share = 1;
  double labeled_share = 1;
  bool global_labeled = false;  ///< some slot of the global batch is labeled
};

/// The slots [begin, end) of a global batch `plan` as one rank's batch, with its shares (see Batch).
struct BatchShard {
  std::vector<SlotPlan> slots;
  double slot_share = 1;
  double labeled_share = 1;
  bool global_labeled = false;
};
BatchShard shard_of(const std::vector<SlotPlan>& plan, const PairDataset& dataset, std::int64_t begin,
                    std::int64_t end);

/// Reads, cleans and caches pairs (after ground removal), then prepares examples. Thread-safe.
class ExampleSource {
 public:
  ExampleSource(PairDataset dataset, DataConfig data, double flip_prob);
  ~ExampleSource();
  ExampleSource(const ExampleSource&) = delete;
  ExampleSource& operator=(const ExampleSource&) = delete;

  const PairDataset& dataset() const { return dataset_; }
  /// The ground-free pair `item`, from the cache or disk. Throws core::FileError naming the file.
  std::shared_ptr<const core::FramePair> pair(std::int64_t item) const;
  /// Prepares the slots of one batch (flip drawn with flip_prob where allowed).
  Batch batch(const std::vector<SlotPlan>& plan, std::int64_t step) const;

 private:
  struct Cache;
  PairDataset dataset_;
  DataConfig data_;
  double flip_prob_;
  std::unique_ptr<Cache> cache_;
};

}  // namespace sceneflow::train
