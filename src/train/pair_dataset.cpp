#include "sceneflow/train/pair_dataset.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>
#include <system_error>

#include "sceneflow/core/error.hpp"
#include "sceneflow/io/cloud_file.hpp"
#include "sceneflow/io/pair_file.hpp"
#include "sceneflow/io/poses.hpp"
#include "sceneflow/io/sequence.hpp"

namespace sceneflow::train {

namespace fs = std::filesystem;

namespace {

std::vector<std::string> sorted_entries(const std::string& folder, bool directories, const std::string& extension) {
  std::vector<std::string> out;
  std::error_code ec;
  fs::directory_iterator it(folder, ec);
  if (ec) throw core::FileError(folder, "cannot list the folder: " + ec.message());
  for (; it != fs::directory_iterator(); it.increment(ec)) {
    if (ec) throw core::FileError(folder, "cannot list the folder: " + ec.message());
    std::error_code e;
    if (directories ? fs::is_directory(it->status(e)) : fs::is_regular_file(it->status(e))) {
      if (extension.empty() || it->path().extension() == extension) out.push_back(it->path().string());
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

void require_folder(const std::string& path) {
  std::error_code ec;
  const auto status = fs::status(path, ec);
  if (status.type() == fs::file_type::not_found) throw core::FileError(path, "no such folder");
  if (status.type() != fs::file_type::directory) throw core::FileError(path, "is not a folder");
}

// The sweep folder of a sequence folder: "<seq>/sweeps" when present (the nuScenes-like layout keeps its
// ground truth beside it, which is never listed), else the folder itself when it holds sweeps.
std::string sweep_folder(const std::string& sequence) {
  const fs::path sweeps = fs::path(sequence) / "sweeps";
  std::error_code ec;
  if (fs::is_directory(sweeps, ec)) return sweeps.string();
  return sequence;
}

// The poses of a sequence: poses.txt in the sequence folder (the parent of sweeps/) or in the sweep folder;
// empty when there is none. A file with another count than the sweeps is an error naming it.
std::vector<Eigen::Matrix4d> sequence_poses(const std::string& sweep_folder, std::int64_t sweeps) {
  const fs::path folder(sweep_folder);
  for (const fs::path& candidate : {folder / "poses.txt", folder.parent_path() / "poses.txt"}) {
    std::error_code ec;
    if (!fs::is_regular_file(candidate, ec)) continue;
    if (candidate.parent_path() != folder && folder.filename() != "sweeps") continue;
    std::vector<Eigen::Matrix4d> poses = io::read_poses(candidate.string());
    if (static_cast<std::int64_t>(poses.size()) != sweeps) {
      throw core::FileError(candidate.string(), "has " + std::to_string(poses.size()) + " poses but the sequence has " +
                                                    std::to_string(sweeps) + " sweeps");
    }
    return poses;
  }
  return {};
}

PairEntry make_entry(std::string file, std::string second, bool labeled, std::int64_t source, std::int64_t group) {
  PairEntry e;
  e.file = std::move(file);
  e.second = std::move(second);
  e.labeled = labeled;
  e.source = source;
  e.group = group;
  return e;
}

bool holds_sweeps(const std::string& folder) {
  for (const std::string& file : sorted_entries(folder, false, "")) {
    if (io::has_cloud_extension(fs::path(file).filename().string())) return true;
  }
  return false;
}

}  // namespace

PairDataset PairDataset::open(const std::vector<DataSource>& sources, bool use_labels, const std::string& key) {
  PairDataset dataset;
  std::int64_t group = 0;
  for (std::size_t s = 0; s < sources.size(); ++s) {
    const DataSource& source = sources[s];
    const bool labeled = use_labels && source.labels;
    if (source.kind == SourceKind::kSimulate) {
      const std::string item = key + "[" + std::to_string(s) + "]";
      auto simulated = std::make_shared<SimulatedSource>();
      simulated->split = source.split;
      sim::DatasetSpec* spec = &simulated->spec;
      try {
        *spec = sim::DatasetSpec::defaults(sim::parse_dataset_preset(source.preset));
        spec->apply_json(source.sim);
        spec->seed = source.sim_seed;
        if (source.split == "train") {
          spec->train = source.scenes;
        } else if (source.split == spec->eval_split()) {
          spec->eval = source.scenes;
        } else if (source.split == "test" && spec->preset == sim::DatasetPreset::kNuscenesLike) {
          spec->test = source.scenes;
        } else {
          throw core::ConfigError("split", "unknown split '" + source.split + "' for " + source.preset);
        }
        spec->validate();
      } catch (const core::ConfigError& e) {
        throw core::ConfigError(item + "." + e.key(), e.reason());
      }
      for (std::int64_t i = 0; i < source.scenes; ++i) {
        PairEntry e = make_entry(source.path, "", labeled, static_cast<std::int64_t>(s), group++);
        e.simulated = simulated;
        e.scene = i;
        dataset.entries_.push_back(std::move(e));
      }
      continue;
    }
    require_folder(source.path);
    SourceKind kind = source.kind;
    const std::vector<std::string> pair_files = sorted_entries(source.path, false, ".npz");
    if (kind == SourceKind::kAuto) kind = pair_files.empty() ? SourceKind::kSequences : SourceKind::kPairs;
    const std::size_t before = dataset.entries_.size();
    if (kind == SourceKind::kPairs && source.has_sweep_range()) {
      throw core::ConfigError(key + "[" + std::to_string(s) + "].first_sweep",
                              "a sweep range applies to sequences, and " + source.path + " holds pair files");
    }
    if (kind == SourceKind::kPairs) {
      if (pair_files.empty()) throw core::FileError(source.path, "holds no .npz pair file");
      for (const std::string& file : pair_files) {
        dataset.entries_.push_back(make_entry(file, "", labeled, static_cast<std::int64_t>(s), group++));
      }
    } else {
      std::vector<std::string> sequences;
      if (holds_sweeps(sweep_folder(source.path))) {
        sequences.push_back(sweep_folder(source.path));
      } else {
        for (const std::string& sub : sorted_entries(source.path, true, "")) {
          const std::string folder = sweep_folder(sub);
          if (holds_sweeps(folder)) sequences.push_back(folder);
        }
      }
      if (sequences.empty()) {
        throw core::FileError(source.path, "holds no sweeps (neither sweep files nor sequence folders with sweeps)");
      }
      for (const std::string& folder : sequences) {
        const io::SweepSequence sequence(folder);
        const auto& paths = sequence.paths();
        const std::vector<Eigen::Matrix4d> poses = sequence_poses(folder, sequence.size());
        // Pairs (k, k + stride) with both sweeps inside first_sweep..last_sweep.
        const std::int64_t end = source.last_sweep < 0 ? sequence.size() - 1
                                                       : std::min(source.last_sweep, sequence.size() - 1);
        for (std::int64_t k = source.first_sweep; k + source.stride <= end; ++k) {
          // Sweeps carry no flow, so these pairs are unlabeled whatever the source says.
          PairEntry e = make_entry(paths[static_cast<std::size_t>(k)],
                                   paths[static_cast<std::size_t>(k + source.stride)], false,
                                   static_cast<std::int64_t>(s), group);
          if (!poses.empty()) {
            e.ego_motion = io::relative_motion(poses[static_cast<std::size_t>(k)],
                                               poses[static_cast<std::size_t>(k + source.stride)]);
          }
          dataset.entries_.push_back(std::move(e));
        }
        ++group;
      }
    }
    if (dataset.entries_.size() == before) {
      if (source.has_sweep_range()) {
        throw core::FileError(source.path, "holds no pair within sweeps " + std::to_string(source.first_sweep) +
                                               ".." + std::to_string(source.last_sweep) + " at stride " +
                                               std::to_string(source.stride));
      }
      throw core::FileError(source.path, "holds no pair (every sequence is shorter than the stride " +
                                             std::to_string(source.stride) + " + 1)");
    }
  }
  if (dataset.entries_.empty()) throw core::ConfigError(key, "no data folder given");
  return dataset;
}

bool PairDataset::all_labeled() const {
  return !entries_.empty() && std::all_of(entries_.begin(), entries_.end(), [](const auto& e) { return e.labeled; });
}

bool PairDataset::any_labeled() const {
  return std::any_of(entries_.begin(), entries_.end(), [](const auto& e) { return e.labeled; });
}

std::string PairDataset::describe(std::int64_t i) const {
  const PairEntry& e = entry(i);
  if (e.simulated) {
    const sim::DatasetSpec& spec = e.simulated->spec;
    return "simulated " + sim::to_string(spec.preset) + " seed " + std::to_string(spec.seed) + " " +
           e.simulated->split + " scene " + std::to_string(e.scene);
  }
  return e.second.empty() ? e.file : e.file + " + " + fs::path(e.second).filename().string();
}

std::pair<PairDataset, PairDataset> PairDataset::split(double fraction, std::uint64_t seed) const {
  if (fraction <= 0) return {*this, PairDataset()};
  std::vector<std::int64_t> groups;
  for (const auto& e : entries_) {
    if (groups.empty() || groups.back() != e.group) groups.push_back(e.group);
  }
  std::mt19937_64 rng(seed ^ 0x5eedf00dULL);
  std::shuffle(groups.begin(), groups.end(), rng);
  const auto held = static_cast<std::size_t>(std::ceil(fraction * static_cast<double>(groups.size())));
  std::vector<std::int64_t> val_groups(groups.end() - static_cast<std::ptrdiff_t>(std::min(held, groups.size())),
                                       groups.end());
  std::sort(val_groups.begin(), val_groups.end());
  PairDataset train, val;
  for (const auto& e : entries_) {
    (std::binary_search(val_groups.begin(), val_groups.end(), e.group) ? val : train).entries_.push_back(e);
  }
  return {train, val};
}

core::FramePair PairDataset::read(std::int64_t i, bool drop_non_finite) const {
  const PairEntry& e = entry(i);
  io::ReadOptions options;
  options.drop_non_finite = drop_non_finite;
  core::FramePair pair;
  if (e.simulated || e.second.empty()) {
    if (e.simulated) {
      pair = sim::make_scene(e.simulated->spec, e.simulated->split, e.scene);
    } else {
      pair = io::read_pair(e.file, options);
    }
    if (!e.labeled) {
      // Unlabeled use: only the ground mask (pre-processing, as the paper's KITTI files) survives.
      pair.flow.reset();
      for (auto* labels : {&pair.labels, &pair.labels2}) {
        for (auto it = labels->begin(); it != labels->end();) {
          it = it->first == "ground" ? std::next(it) : labels->erase(it);
        }
      }
    } else if (!pair.flow) {
      throw core::FileError(e.file, "has no ground-truth flow, which the objective needs (labeled source)");
    }
  } else {
    pair.pos1 = io::read_cloud(e.file, options).xyz;
    pair.pos2 = io::read_cloud(e.second, options).xyz;
    pair.ego_motion = e.ego_motion;
  }
  if (pair.pos1.rows() == 0) throw core::FileError(e.file, "frame 1 is empty");
  if (pair.pos2.rows() == 0) throw core::FileError(e.second.empty() ? e.file : e.second, "frame 2 is empty");
  return pair;
}

void PairDataset::append(const PairDataset& other) {
  entries_.insert(entries_.end(), other.entries_.begin(), other.entries_.end());
}

core::FramePair compensate_for_training(const core::FramePair& pair, registration::EgoMotion source,
                                        const std::string& name, double icp_voxel) {
  if (source == registration::EgoMotion::kNone) return pair;
  registration::EgoMotionOptions options;
  options.source = source;
  options.icp.voxel_size = icp_voxel;
  try {
    return registration::compensate(pair, registration::estimate_ego_motion(pair, pair.pos1, pair.pos2, options));
  } catch (const core::FileError&) {
    throw;
  } catch (const core::Error& e) {
    throw core::FileError(name, std::string("data.ego_motion: ") + e.what());
  }
}

core::FramePair crop_for_training(const core::FramePair& pair, double fov_deg, const std::string& name) {
  if (fov_deg >= 360.0) return pair;
  core::FramePair out =
      core::select_points(pair, data::within_azimuth(pair.pos1, fov_deg), data::within_azimuth(pair.pos2, fov_deg));
  if (out.pos1.rows() == 0 || out.pos2.rows() == 0) {
    throw core::FileError(name, "no points left in the forward field of view (data.crop_fov_deg)");
  }
  return out;
}

core::FramePair remove_ground_for_training(const core::FramePair& pair, const data::GroundRemovalOptions& options,
                                           const std::string& name) {
  if (options.method == data::GroundRemoval::kNone) return pair;
  if (options.method == data::GroundRemoval::kLabels &&
      (pair.labels.count("ground") == 0 || pair.labels2.count("ground") == 0)) {
    throw core::FileError(name, "has no ground labels for both frames, which data.ground = labels needs");
  }
  core::FramePair out;
  try {
    out = data::remove_ground(pair, options);
  } catch (const core::FileError&) {
    throw;
  } catch (const core::Error& e) {
    throw core::FileError(name, std::string("ground removal failed: ") + e.what());
  }
  if (out.pos1.rows() == 0 || out.pos2.rows() == 0) {
    throw core::FileError(name, "no points left after ground removal (data.ground)");
  }
  return out;
}

}  // namespace sceneflow::train
