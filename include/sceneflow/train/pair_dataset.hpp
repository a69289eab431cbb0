#pragma once
/// The training and validation pairs of a run: folders of pair files or of sweep sequences, listed up front,
/// read on demand with their labels kept only where the objective may use them.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "sceneflow/core/point_cloud.hpp"
#include "sceneflow/sim/dataset.hpp"
#include "sceneflow/data/transforms.hpp"
#include "sceneflow/train/train_config.hpp"

namespace sceneflow::train {

/// The simulator behind a `simulate` data source.
struct SimulatedSource {
  sim::DatasetSpec spec;
  std::string split;
};

/// One pair: a pair file, two sweeps of a sequence, or a scene the simulator makes on demand.
struct PairEntry {
  std::string file;    ///< pair file (.npz), or the first sweep
  std::string second;  ///< the second sweep; empty for a pair file
  /// Whether the ground-truth flow is kept when the pair is read. False drops the flow (and every label
  /// but "ground") right after parsing, so nothing downstream can reach it.
  bool labeled = false;
  std::int64_t source = 0;  ///< index into the config's source list
  std::int64_t group = 0;   ///< scene group (a pair file, or a whole sequence) for held-out splits
  /// Sequence pairs with a poses.txt beside the sweeps: the ego motion between the two sweeps.
  std::optional<Eigen::Matrix4d> ego_motion;
  /// Simulated pairs: the simulator settings and split (shared by the source's entries) and the scene index
  /// within that split; null for files on disk.
  std::shared_ptr<const SimulatedSource> simulated;
  std::int64_t scene = -1;
};

class PairDataset {
 public:
  PairDataset() = default;

  /// Lists the pairs of `sources`. `use_labels`: whether the flow of sources with labels = true is kept.
  /// Throws core::FileError naming the folder when it is missing, not a folder, or holds no pair.
  /// `key` names the source list in errors ("data.train").
  static PairDataset open(const std::vector<DataSource>& sources, bool use_labels, const std::string& key);

  std::int64_t size() const { return static_cast<std::int64_t>(entries_.size()); }
  bool empty() const { return entries_.empty(); }
  const PairEntry& entry(std::int64_t i) const { return entries_.at(static_cast<std::size_t>(i)); }
  const std::vector<PairEntry>& entries() const { return entries_; }
  /// True when every pair keeps its flow.
  bool all_labeled() const;
  /// True when some pair keeps its flow.
  bool any_labeled() const;
  /// "<path>" of the pair (both sweeps for a sequence pair), for messages.
  std::string describe(std::int64_t i) const;

  /// Splits off the last ceil(fraction · groups) scene groups of a seeded shuffle as held-out validation
  /// scenes (whole sequences stay together). Returns {train, validation}; fraction 0 gives {*this, empty}.
  std::pair<PairDataset, PairDataset> split(double fraction, std::uint64_t seed) const;

  /// Reads pair i: flow present iff entry(i).labeled. Throws core::FileError naming the file.
  core::FramePair read(std::int64_t i, bool drop_non_finite) const;

  /// Appends the entries of `other` (source indices kept).
  void append(const PairDataset& other);

  /// Whether pair i is made by the simulator on demand (and so is not worth caching).
  bool simulated(std::int64_t i) const { return entry(i).simulated != nullptr; }

 private:
  std::vector<PairEntry> entries_;
};

/// Ground removal for training: like data::remove_ground, with errors naming the file.
/// Keeps the points of each frame within the forward field of view `fov_deg` (360: the pair unchanged);
/// an empty frame afterwards is a core::FileError naming `name`.
core::FramePair crop_for_training(const core::FramePair& pair, double fov_deg, const std::string& name);

core::FramePair remove_ground_for_training(const core::FramePair& pair, const data::GroundRemovalOptions& options,
                                           const std::string& name);

/// Ego-motion compensation for training (data.ego_motion): frame 2 mapped into frame 1, flow replaced by the
/// residual; `pair` is already free of ground. `icp_voxel`: IcpOptions::voxel_size for `icp`. Errors (no
/// poses for `poses`) name `name`.
core::FramePair compensate_for_training(const core::FramePair& pair, registration::EgoMotion source,
                                        const std::string& name, double icp_voxel = 0.0);

}  // namespace sceneflow::train
