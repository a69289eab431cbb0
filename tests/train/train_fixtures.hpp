#pragma once

// Tiny on-disk datasets for the training tests, built in code from fixed seeds: KITTI-layout pair files
// (with ground points and labels) and nuScenes-like sweep sequences.

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <random>
#include <string>

#include "nn/small_model.hpp"
#include "sceneflow/core/point_cloud.hpp"
#include "sceneflow/io/raw_sweeps.hpp"
#include "sceneflow/io/scene_flow_npz.hpp"

namespace sceneflow::test {

namespace fs = std::filesystem;

/// A fresh folder under the system temp dir, removed when the object goes.
class TempDir {
 public:
  explicit TempDir(const std::string& name)
      : path_(fs::temp_directory_path() / ("sceneflow_train_" + name + "_" + std::to_string(::getpid()))) {
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const fs::path& path() const { return path_; }
  std::string str(const std::string& sub = "") const { return sub.empty() ? path_.string() : (path_ / sub).string(); }

 private:
  fs::path path_;
};

/// A scene of `n` non-ground points in a 8 m box plus `ground` points at z = -1.7, moved by a small yaw and
/// a translation, with the points of one corner moving on like a car. Labels "ground" in both frames.
inline core::FramePair synthetic_pair(std::int64_t n, std::int64_t ground, std::uint64_t seed,
                                      float flow_scale = 1.0f) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(-4.f, 4.f), h(-1.2f, 1.0f);
  const std::int64_t total = n + ground;
  core::FramePair pair;
  pair.pos1.resize(total, 3);
  for (std::int64_t i = 0; i < total; ++i) pair.pos1.row(i) << u(rng), u(rng), i < n ? h(rng) : -1.7f;
  const float yaw = 0.02f * static_cast<float>(seed % 5), c = std::cos(yaw), s = std::sin(yaw);
  const Eigen::Vector3f t(0.3f + 0.05f * static_cast<float>(seed % 3), -0.1f, 0.f);
  core::Points flow(total, 3);
  for (std::int64_t i = 0; i < total; ++i) {
    const Eigen::Vector3f p = pair.pos1.row(i).transpose();
    Eigen::Vector3f q(c * p.x() - s * p.y(), s * p.x() + c * p.y(), p.z());
    q += t;
    if (i < n && p.x() > 1.5f && p.y() > 1.5f) q += Eigen::Vector3f(0.25f, 0.1f, 0.f);
    flow.row(i) = (q - p).transpose() * flow_scale;
  }
  pair.pos2 = pair.pos1 + flow / flow_scale;
  pair.flow = flow;
  pair.labels["ground"].assign(static_cast<std::size_t>(total), 0);
  pair.labels2["ground"].assign(static_cast<std::size_t>(total), 0);
  for (std::int64_t i = n; i < total; ++i) {
    pair.labels["ground"][static_cast<std::size_t>(i)] = 1;
    pair.labels2["ground"][static_cast<std::size_t>(i)] = 1;
  }
  return pair;
}

/// Writes `count` KITTI-layout pair files 000000.npz ... into `folder`.
inline void write_pairs(const fs::path& folder, int count, std::int64_t n, std::uint64_t seed,
                        float flow_scale = 1.0f) {
  fs::create_directories(folder);
  for (int i = 0; i < count; ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "%06d.npz", i);
    io::write_kitti_sceneflow((folder / name).string(),
                              synthetic_pair(n, 16, seed + static_cast<std::uint64_t>(i), flow_scale));
  }
}

/// Writes `sequences` nuScenes-like sequences seq_XXXX/sweeps/*.pcd.bin of `sweeps` sweeps each; with
/// `poisoned_truth` a ground_truth/ folder of unreadable .npz files sits beside each sweeps/ folder.
inline void write_sequences(const fs::path& folder, int sequences, int sweeps, std::int64_t n, std::uint64_t seed,
                            bool poisoned_truth = false) {
  for (int q = 0; q < sequences; ++q) {
    char name[32];
    std::snprintf(name, sizeof name, "seq_%04d", q);
    const fs::path seq = folder / name;
    fs::create_directories(seq / "sweeps");
    core::FramePair pair = synthetic_pair(n, 0, seed + static_cast<std::uint64_t>(q));
    core::Points pos = pair.pos1;
    const core::Points step = *pair.flow;
    for (int k = 0; k < sweeps; ++k) {
      core::PointCloud cloud;
      cloud.xyz = pos;
      std::snprintf(name, sizeof name, "%06d.pcd.bin", k);
      io::write_nuscenes_bin((seq / "sweeps" / name).string(), cloud);
      pos += step;
    }
    if (poisoned_truth) {
      fs::create_directories(seq / "ground_truth");
      for (int k = 0; k + 1 < sweeps; ++k) {
        std::snprintf(name, sizeof name, "%06d.npz", k);
        std::FILE* f = std::fopen((seq / "ground_truth" / name).string().c_str(), "wb");
        std::fputs("not an npz archive", f);
        std::fclose(f);
      }
    }
  }
}

/// A config for the small test model: N = 64 points, batch 2, logging every step.
inline nlohmann::json small_config(const std::string& train_folder, const std::string& objective) {
  nlohmann::json model = nn::flownet3d_options_to_json(small_options().init_seed(3));
  return {{"seed", 5},
          {"data", {{"train", train_folder}, {"num_points", 64}, {"ground", "none"}, {"workers", 2}}},
          {"model", model},
          {"objective", {{"type", objective}}},
          {"optim", {{"lr", 1e-3}}},
          {"schedule", {{"steps", 6}, {"batch_size", 2}, {"log_every", 1}, {"val_every", 0}, {"checkpoint_every", 2}}}};
}

}  // namespace sceneflow::test
