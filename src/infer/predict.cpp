#include "sceneflow/infer/predict.hpp"

#include <ATen/ATen.h>
#include <c10/core/Device.h>
#include <torch/csrc/autograd/grad_mode.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <unordered_map>

#include "sceneflow/core/error.hpp"
#include "sceneflow/core/parallel.hpp"
#include "sceneflow/core/voxel_key.hpp"
#include "sceneflow/nn/motion_gate.hpp"
#include "sceneflow/ops/point_ops.hpp"

namespace sceneflow::infer {

Protocol parse_protocol(const std::string& text, const std::string& key) {
  if (text == "interpolate") return Protocol::kInterpolate;
  if (text == "chunks") return Protocol::kChunks;
  if (text == "chunks-all") return Protocol::kChunksAll;
  if (text == "patches") return Protocol::kPatches;
  throw core::ConfigError(key,
                          "unknown protocol '" + text + "' (expected interpolate, chunks, chunks-all or patches)");
}

std::string to_string(Protocol protocol) {
  switch (protocol) {
    case Protocol::kInterpolate: return "interpolate";
    case Protocol::kChunks: return "chunks";
    case Protocol::kChunksAll: return "chunks-all";
    case Protocol::kPatches: return "patches";
  }
  return "interpolate";
}

Sampling parse_sampling(const std::string& text, const std::string& key) {
  if (text == "fps") return Sampling::kFarthestPoint;
  if (text == "random") return Sampling::kRandom;
  throw core::ConfigError(key, "unknown sampling '" + text + "' (expected fps or random)");
}

GroundFlow parse_ground_flow(const std::string& text, const std::string& key) {
  if (text == "rigid") return GroundFlow::kRigid;
  if (text == "zero") return GroundFlow::kZero;
  throw core::ConfigError(key, "unknown ground flow '" + text + "' (expected rigid or zero)");
}

namespace {

using Indices = std::vector<std::int64_t>;

at::Tensor to_tensor(const core::Points& points) {
  return at::from_blob(const_cast<float*>(points.data()), {points.rows(), 3}, at::kFloat).clone();
}

// [B,n,3] from B index windows into `points` (already centred).
at::Tensor gather_windows(const core::Points& points, const std::vector<Indices>& windows) {
  const auto b = static_cast<std::int64_t>(windows.size());
  const auto n = static_cast<std::int64_t>(windows.front().size());
  at::Tensor out = at::empty({b, n, 3}, at::kFloat);
  float* dst = out.data_ptr<float>();
  for (std::int64_t w = 0; w < b; ++w) {
    for (std::int64_t i = 0; i < n; ++i) {
      const std::int64_t src = windows[static_cast<std::size_t>(w)][static_cast<std::size_t>(i)];
      for (int c = 0; c < 3; ++c) *dst++ = points(src, c);
    }
  }
  return out;
}

// Window [start, start + n) of a cloud of `size` points; a cloud shorter than
// n repeats its indices cyclically.
Indices window(std::int64_t start, std::int64_t n, std::int64_t size) {
  Indices out(static_cast<std::size_t>(n));
  for (std::int64_t i = 0; i < n; ++i) out[static_cast<std::size_t>(i)] = (start + i) % size;
  return out;
}

Indices sample(const core::Points& points, std::int64_t n, Sampling sampling, std::mt19937_64& rng) {
  if (sampling == Sampling::kRandom || n >= points.rows()) {
    // The FPS op repeats index 0 once every point is chosen; the data rule cycles, so use it for n >= N.
    return sampling == Sampling::kRandom ? data::random_subsample(points.rows(), n, rng)
                                         : data::farthest_point_subsample(points, n);
  }
  // The vectorised, parallel op (same start and tie rule as data::farthest_point_subsample).
  const at::Tensor idx = ops::farthest_point_sample(to_tensor(points).unsqueeze(0), n).contiguous();
  const std::int64_t* p = idx.data_ptr<std::int64_t>();
  return Indices(p, p + n);
}

// The frames the network sees (centred, ground-free) and their colours (null: zero features).
struct Frames {
  const core::Points& pos1;
  const core::Points& pos2;
  const core::Points* color1 = nullptr;
  const core::Points* color2 = nullptr;
  const std::vector<std::uint8_t>* wanted = nullptr;  // NetworkInput::wanted, where given
};

// [B,n,3] colours of the windows, or undefined (zero features) without colours.
at::Tensor gather_colors(const core::Points* colors, const std::vector<Indices>& windows) {
  return colors ? gather_windows(*colors, windows) : at::Tensor();
}

at::Tensor run_model(nn::FlowNet3D& model, const at::Tensor& pos1, const at::Tensor& pos2, const at::Tensor& color1,
                     const at::Tensor& color2, const InferenceOptions& options) {
  const c10::Device device(options.device);
  const auto on_device = [&device](const at::Tensor& t) { return t.defined() ? t.to(device) : t; };
  const nn::FlowNet3DOutput out =
      model->forward_parts(pos1.to(device), pos2.to(device), on_device(color1), on_device(color2));
  if (options.gate_threshold <= 0.0) return out.flow.to(at::kCPU).contiguous();
  return nn::hard_gated(out.flow, out.gate_logit, options.gate_threshold).to(at::kCPU).contiguous();
}

// Indices of the points within options.max_range_m (horizontal; 0: any) and options.fov_deg of +x.
Indices in_domain(const core::Points& points, const InferenceOptions& options) {
  Indices out;
  const double half = options.fov_deg / 2.0 * 3.14159265358979323846 / 180.0;
  const double range2 = options.max_range_m * options.max_range_m;
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    const double x = points(i, 0), y = points(i, 1);
    if (options.max_range_m > 0 && x * x + y * y > range2) continue;
    if (options.fov_deg < 360.0 && std::abs(std::atan2(y, x)) > half) continue;
    out.push_back(i);
  }
  return out;
}

// How far (m) from a wanted point that a patch holds another wanted point may be and take its flow by
// interpolation, seeding no patch of its own (below the clusters' 1.25 m linkage). Chosen on the validation sets
// (kitti-like seed 12, KITTI drive 0005 sweeps 110-119), where it changes no score; on the Argoverse 2 sweeps it
// saves 2 of 21 patches.
constexpr double kPatchReach = 1.0;

// The patch protocol (Protocol::kPatches).
void predict_patches(nn::FlowNet3D& model, const Frames& frames, const InferenceOptions& options, core::Points& flow,
                     std::vector<std::uint8_t>& predicted) {
  const core::Points& pos1 = frames.pos1;
  const core::Points& pos2 = frames.pos2;
  const std::int64_t n = options.num_points;
  const std::int64_t n1 = pos1.rows();
  // Without a mask, 2·N1/N seeds by farthest-point sampling cover the frame about twice. With one, seeds are
  // taken among the kWanted points not yet in a patch, each the farthest from the seeds so far, until every one
  // is in a patch or within kPatchReach of a wanted point in one: a few patches cover a few moving objects,
  // wherever they are. kWantedIfCovered points seed none, and keep the network's flow where a patch holds them.
  const std::vector<std::uint8_t>* wanted = frames.wanted;
  const auto is_needed = [wanted](std::int64_t i) {
    return !wanted || (*wanted)[static_cast<std::size_t>(i)] == NetworkInput::kWanted;
  };
  const auto is_wanted = [wanted](std::int64_t i) {
    return !wanted || (*wanted)[static_cast<std::size_t>(i)] != NetworkInput::kNotWanted;
  };
  Indices seed_index;
  std::vector<Indices> seed_patch1;  // each seed's frame-1 patch, where the covering found it already
  if (wanted) {
    Indices rows;
    for (std::int64_t i = 0; i < n1; ++i) {
      if (is_needed(i)) rows.push_back(i);
    }
    if (rows.empty()) return;
    std::vector<std::uint8_t> covered(static_cast<std::size_t>(n1), 0);
    std::vector<float> gap(rows.size(), std::numeric_limits<float>::infinity());
    std::size_t next = 0;  // the first wanted point starts, as farthest-point sampling's first index does
    // A wanted point within kPatchReach of a wanted point in a patch is not worth a patch of its own: the flow
    // of the points nearest it is interpolated to it below. The needed rows no patch holds, by cell of that side.
    const auto cell_of = [&pos1](std::int64_t i) {
      return core::voxel_of(pos1(i, 0), pos1(i, 1), pos1(i, 2), kPatchReach);
    };
    std::unordered_map<core::VoxelKey, Indices, core::VoxelHash> open_rows;
    for (std::int64_t i : rows) open_rows[cell_of(i)].push_back(i);
    const auto r2 = static_cast<float>(kPatchReach * kPatchReach);
    // Marks the open rows within reach of the patch's point p reached (2), and drops them and those in a patch.
    const auto reach_from = [&](std::int64_t p) {
      const core::VoxelKey c = cell_of(p);
      const auto done = [&](std::int64_t q) {
        auto& state = covered[static_cast<std::size_t>(q)];
        if (state == 0 && (pos1.row(q) - pos1.row(p)).squaredNorm() <= r2) state = 2;
        return state != 0;
      };
      for (std::int64_t dx = -1; dx <= 1; ++dx) {
        for (std::int64_t dy = -1; dy <= 1; ++dy) {
          for (std::int64_t dz = -1; dz <= 1; ++dz) {
            const auto it = open_rows.find({c.x + dx, c.y + dy, c.z + dz});
            if (it == open_rows.end()) continue;
            it->second.erase(std::remove_if(it->second.begin(), it->second.end(), done), it->second.end());
          }
        }
      }
    };
    while (true) {
      const std::int64_t seed = rows[next];
      const Eigen::Vector3f centre = pos1.row(seed).transpose();
      Indices patch = data::nearest_indices(pos1, centre, n);
      for (std::int64_t i : patch) covered[static_cast<std::size_t>(i)] = 1;
      for (std::int64_t i : patch) {
        if (is_wanted(i)) reach_from(i);
      }
      seed_index.push_back(seed);
      seed_patch1.push_back(std::move(patch));
      float farthest = -1.f;
      for (std::size_t k = 0; k < rows.size(); ++k) {
        gap[k] = std::min(gap[k], (pos1.row(rows[k]).transpose() - centre).squaredNorm());
        if (!covered[static_cast<std::size_t>(rows[k])] && gap[k] > farthest) {
          farthest = gap[k];
          next = k;
        }
      }
      if (farthest < 0.f) break;  // every wanted point is in a patch
    }
  } else {
    const std::int64_t seeds = std::min(n1, std::max<std::int64_t>(1, (2 * n1 + n - 1) / n));
    std::mt19937_64 unused(0);  // farthest-point sampling draws nothing
    seed_index = sample(pos1, seeds, Sampling::kFarthestPoint, unused);
  }
  const auto seeds = static_cast<std::int64_t>(seed_index.size());
  std::vector<float> best(static_cast<std::size_t>(n1), std::numeric_limits<float>::infinity());
  const auto batch = std::max<std::int64_t>(1, options.batch_size);
  for (std::int64_t first = 0; first < seeds; first += batch) {
    const std::int64_t last = std::min(seeds, first + batch);
    const auto b = last - first;
    std::vector<Indices> patches1(static_cast<std::size_t>(b)), patches2(static_cast<std::size_t>(b));
    at::Tensor in1 = at::empty({b, n, 3}, at::kFloat), in2 = at::empty({b, n, 3}, at::kFloat);
    float* const data1 = in1.data_ptr<float>();
    float* const data2 = in2.data_ptr<float>();
    // The batch's patches are gathered side by side: each scans both frames.
#pragma omp parallel for schedule(dynamic, 1) if (b > 1)
    for (std::int64_t k = first; k < last; ++k) {
      const Eigen::Vector3f centre = pos1.row(seed_index[static_cast<std::size_t>(k)]).transpose();
      Indices idx1 = seed_patch1.empty() ? data::nearest_indices(pos1, centre, n)
                                         : std::move(seed_patch1[static_cast<std::size_t>(k)]);
      Indices idx2 = data::nearest_indices(pos2, centre, n);
      core::Points p1 = core::select_rows(pos1, idx1), p2 = core::select_rows(pos2, idx2);
      const Eigen::Vector3f offset = -data::centroid(p1);
      data::translate(p1, offset);
      data::translate(p2, offset);
      std::copy_n(p1.data(), n * 3, data1 + (k - first) * n * 3);
      std::copy_n(p2.data(), n * 3, data2 + (k - first) * n * 3);
      patches1[static_cast<std::size_t>(k - first)] = std::move(idx1);
      patches2[static_cast<std::size_t>(k - first)] = std::move(idx2);
    }
    const at::Tensor out = run_model(model, in1, in2, gather_colors(frames.color1, patches1),
                                     gather_colors(frames.color2, patches2), options);
    const float* src = out.data_ptr<float>();
    for (std::int64_t k = first; k < last; ++k) {
      const Eigen::Vector3f centre = pos1.row(seed_index[static_cast<std::size_t>(k)]).transpose();
      const Indices& idx1 = patches1[static_cast<std::size_t>(k - first)];
      for (std::int64_t i = 0; i < n; ++i) {
        const auto p = static_cast<std::size_t>(idx1[static_cast<std::size_t>(i)]);
        if (!is_wanted(static_cast<std::int64_t>(p))) continue;  // in the patch for its context only
        const float d = (pos1.row(static_cast<Eigen::Index>(p)).transpose() - centre).squaredNorm();
        const float* f = src + ((k - first) * n + i) * 3;
        if (d < best[p]) {
          best[p] = d;
          flow.row(static_cast<Eigen::Index>(p)) << f[0], f[1], f[2];
          predicted[p] = 1;
        }
      }
    }
  }
  Indices done, missing;
  for (std::int64_t i = 0; i < n1; ++i) {
    if (predicted[static_cast<std::size_t>(i)]) {
      done.push_back(i);
    } else if (is_needed(i)) {
      missing.push_back(i);
    }
  }
  if (missing.empty() || done.empty()) return;
  const core::Points known = core::select_rows(pos1, done);
  const at::Tensor filled = ops::three_interpolate(to_tensor(core::select_rows(pos1, missing)).unsqueeze(0),
                                                   to_tensor(known).unsqueeze(0),
                                                   to_tensor(core::select_rows(flow, done)).unsqueeze(0))
                                .contiguous();
  const float* f = filled.data_ptr<float>();
  for (std::size_t i = 0; i < missing.size(); ++i, f += 3) {
    flow.row(missing[i]) << f[0], f[1], f[2];
    predicted[static_cast<std::size_t>(missing[i])] = 1;
  }
}

// Flow of the frame-1 points of (pos1, pos2), both already centred and free of ground.
void predict_centred(nn::FlowNet3D& model, const Frames& frames, const InferenceOptions& options, core::Points& flow,
                     std::vector<std::uint8_t>& predicted) {
  const core::Points& pos1 = frames.pos1;
  const core::Points& pos2 = frames.pos2;
  const std::int64_t n = options.num_points;
  const std::int64_t n1 = pos1.rows(), n2 = pos2.rows();
  flow = core::Points::Zero(n1, 3);
  predicted.assign(static_cast<std::size_t>(n1), 0);

  if (options.protocol == Protocol::kInterpolate) {
    std::mt19937_64 rng(options.seed);
    const Indices idx1 = sample(pos1, n, options.sampling, rng);
    const Indices idx2 = sample(pos2, n, options.sampling, rng);
    const at::Tensor sampled1 = gather_windows(pos1, {idx1});
    const at::Tensor sampled_flow =
        run_model(model, sampled1, gather_windows(pos2, {idx2}), gather_colors(frames.color1, {idx1}),
                  gather_colors(frames.color2, {idx2}), options);
    const at::Tensor full = ops::three_interpolate(to_tensor(pos1).unsqueeze(0), sampled1, sampled_flow);
    std::copy_n(full.data_ptr<float>(), n1 * 3, flow.data());
    std::fill(predicted.begin(), predicted.end(), 1);
    return;
  }

  if (options.protocol == Protocol::kPatches) {
    predict_patches(model, frames, options, flow, predicted);
    return;
  }
  if (frames.wanted) throw core::ConfigError("protocol", "a network run on part of the points needs the patch protocol");

  std::vector<std::pair<Indices, Indices>> windows;
  for (std::int64_t start = 0; start + n <= n1 && start + n <= n2; start += n) {
    windows.emplace_back(window(start, n, n1), window(start, n, n2));
  }
  if (options.protocol == Protocol::kChunksAll) {
    const std::int64_t covered = windows.empty() ? 0 : static_cast<std::int64_t>(windows.size()) * n;
    if (covered < n1) {
      const std::int64_t start1 = std::max<std::int64_t>(0, n1 - n);
      const std::int64_t start2 = std::max<std::int64_t>(0, std::min(start1, n2 - n));
      windows.emplace_back(window(start1, n, n1), window(start2, n, n2));
    }
  }
  const auto batch = std::max<std::int64_t>(1, options.batch_size);
  for (std::size_t first = 0; first < windows.size(); first += static_cast<std::size_t>(batch)) {
    const std::size_t last = std::min(windows.size(), first + static_cast<std::size_t>(batch));
    std::vector<Indices> w1, w2;
    for (std::size_t w = first; w < last; ++w) {
      w1.push_back(windows[w].first);
      w2.push_back(windows[w].second);
    }
    const at::Tensor out = run_model(model, gather_windows(pos1, w1), gather_windows(pos2, w2),
                                     gather_colors(frames.color1, w1), gather_colors(frames.color2, w2), options);
    const float* src = out.data_ptr<float>();
    for (std::size_t w = 0; w < w1.size(); ++w) {
      for (std::int64_t i = 0; i < n; ++i, src += 3) {
        const auto p = static_cast<std::size_t>(w1[w][static_cast<std::size_t>(i)]);
        if (predicted[p]) continue;
        flow.row(static_cast<Eigen::Index>(p)) << src[0], src[1], src[2];
        predicted[p] = 1;
      }
    }
  }
}

// predict_centred, options.passes times: each pass from the frame-1 points moved by the flow so far.
// The moved points keep their colours.
void predict_passes(nn::FlowNet3D& model, const Frames& frames, const InferenceOptions& options, core::Points& flow,
                    std::vector<std::uint8_t>& predicted) {
  predict_centred(model, frames, options, flow, predicted);
  for (int pass = 1; pass < options.passes; ++pass) {
    core::Points step;
    std::vector<std::uint8_t> step_predicted;
    const core::Points moved = frames.pos1 + flow;
    predict_centred(model, Frames{moved, frames.pos2, frames.color1, frames.color2, frames.wanted}, options, step,
                    step_predicted);
    for (Eigen::Index i = 0; i < flow.rows(); ++i) {
      if (predicted[static_cast<std::size_t>(i)] && step_predicted[static_cast<std::size_t>(i)])
        flow.row(i) += step.row(i);
    }
  }
}

}  // namespace

NetworkFrames network_frames(const core::FramePair& pair, const InferenceOptions& options) {
  if (pair.pos1.rows() == 0 || pair.pos2.rows() == 0) throw core::Error("inference: a frame of the pair is empty");
  NetworkFrames frames;
  core::run_both([&] { frames.keep1 = data::non_ground(pair.pos1, options.ground, data::ground_labels(pair.labels)); },
                 [&] { frames.keep2 = data::non_ground(pair.pos2, options.ground, data::ground_labels(pair.labels2)); });
  if (frames.keep1.empty() || frames.keep2.empty()) throw core::Error("inference: no points left after ground removal");
  return frames;
}

NetworkInput network_input(const core::FramePair& pair, const InferenceOptions& options) {
  return network_input(pair, options, network_frames(pair, options));
}

NetworkInput network_input(const core::FramePair& pair, const InferenceOptions& options, NetworkFrames frames) {
  if (pair.pos1.rows() == 0 || pair.pos2.rows() == 0) throw core::Error("inference: a frame of the pair is empty");
  if (options.num_points <= 0) throw core::ConfigError("num_points", "must be positive");
  if (frames.keep1.empty() || frames.keep2.empty()) throw core::Error("inference: no points left after ground removal");
  const auto within = [](const data::Indices& rows, Eigen::Index size) {
    return std::all_of(rows.begin(), rows.end(), [size](std::int64_t r) { return r >= 0 && r < size; });
  };
  if (!within(frames.keep1, pair.pos1.rows()) || !within(frames.keep2, pair.pos2.rows()) ||
      (frames.index2 && frames.index2->size() != static_cast<std::int64_t>(frames.keep2.size()))) {
    throw core::Error("inference: the given non-ground rows or kd-tree do not match the pair");
  }
  NetworkInput in;
  in.keep1 = std::move(frames.keep1);
  in.keep2 = std::move(frames.keep2);
  const core::Points all1 = core::select_rows(pair.pos1, in.keep1);
  core::Points all2 = core::select_rows(pair.pos2, in.keep2);
  if (options.ego.source == registration::EgoMotion::kIcp) {
    in.index2 = frames.index2 ? std::move(frames.index2) : std::make_shared<const registration::PointIndex>(all2);
  }
  if (options.ego.source != registration::EgoMotion::kNone) {
    // Registered on every non-ground point, whatever range the network covers.
    const registration::EgoMotionEstimate estimate =
        in.index2 ? registration::estimate_ego_motion_fit(pair, all1, *in.index2, options.ego)
                  : registration::estimate_ego_motion_fit(pair, all1, all2, options.ego);
    in.ego = estimate.motion;
    in.ego_fit = estimate.fit;
    all2 = in.ego->inverse().apply(all2);
  }
  // The network's domain: points within max_range_m and fov_deg (frame 2 in frame-1 coordinates when
  // compensated); the other non-ground points get the flow the ground gets.
  in.domain1 = in_domain(all1, options);
  in.domain2 = in_domain(all2, options);
  if (in.domain1.empty() || in.domain2.empty()) {
    throw core::Error("inference: no point of a frame lies within the network's range and field of view");
  }
  in.pos1 = core::select_rows(all1, in.domain1);
  in.pos2 = core::select_rows(all2, in.domain2);
  if (options.features == data::InputFeatures::kColor) {
    in.color1 = core::select_rows(core::select_rows(data::frame_colors(pair, 1), in.keep1), in.domain1);
    in.color2 = core::select_rows(core::select_rows(data::frame_colors(pair, 2), in.keep2), in.domain2);
  }
  in.uncentred1 = in.pos1;
  const Eigen::Vector3f offset = -data::centroid(in.pos1);
  data::translate(in.pos1, offset);
  data::translate(in.pos2, offset);
  return in;
}

FlowPrediction predict_flow(nn::FlowNet3D& model, const core::FramePair& pair, const InferenceOptions& options) {
  return predict_flow(model, pair, network_input(pair, options), options);
}

FlowPrediction predict_flow(nn::FlowNet3D& model, const core::FramePair& pair, const NetworkInput& input,
                            const InferenceOptions& options) {
  if (options.gate_threshold > 0.0 && !model->options().motion_gate()) {
    throw core::ConfigError("gate_threshold", "the model has no motion gate");
  }
  if (options.passes < 1) throw core::ConfigError("passes", "must be at least 1");
  model->eval();
  at::NoGradGuard no_grad;
  model->to(c10::Device(options.device));
  const data::Indices& keep1 = input.keep1;
  const data::Indices& domain1 = input.domain1;
  const bool compensated = input.ego.has_value();
  const registration::RigidMotion ego = input.ego.value_or(registration::RigidMotion{});

  core::Points flow;
  std::vector<std::uint8_t> predicted;
  if (options.features == data::InputFeatures::kColor && !input.color1) {
    throw core::Error("inference: colour features asked for, but the prepared input has no colours");
  }
  if (input.color1 && model->options().in_features() != 3) {
    throw core::ConfigError(
        "features", "color needs a model with in_features 3, got " + std::to_string(model->options().in_features()));
  }
  const bool partial = !input.wanted.empty();
  if (partial && input.wanted.size() != domain1.size()) {
    throw core::Error("inference: the wanted mask does not match the network's frame-1 points");
  }
  if (partial && !compensated) {
    throw core::ConfigError("ego_motion", "a network run on part of the points gives the rest the ego flow: give one");
  }
  const Frames frames{input.pos1, input.pos2, input.color1 ? &*input.color1 : nullptr,
                      input.color2 ? &*input.color2 : nullptr, partial ? &input.wanted : nullptr};
  predict_passes(model, frames, options, flow, predicted);
  if (compensated) flow = registration::compose_flow(input.uncentred1, ego, flow);

  FlowPrediction result;
  if (compensated) result.ego_motion = ego;
  result.ego_fit = input.ego_fit;
  result.non_ground2 = input.keep2;
  const std::int64_t n1 = pair.pos1.rows();
  result.flow = core::Points::Zero(n1, 3);
  result.predicted.assign(static_cast<std::size_t>(n1), 0);
  result.ground.assign(static_cast<std::size_t>(n1), 1);
  result.from_network.assign(static_cast<std::size_t>(n1), 0);
  for (std::int64_t k : keep1) result.ground[static_cast<std::size_t>(k)] = 0;
  Indices kept_predicted;
  for (std::size_t i = 0; i < domain1.size(); ++i) {
    const auto p = static_cast<std::size_t>(keep1[static_cast<std::size_t>(domain1[i])]);
    result.predicted[p] = predicted[i];
    result.from_network[p] = predicted[i];
    result.flow.row(static_cast<Eigen::Index>(p)) = flow.row(static_cast<Eigen::Index>(i));
    if (predicted[i]) kept_predicted.push_back(static_cast<std::int64_t>(p));
  }
  if (domain1.size() == static_cast<std::size_t>(n1) && !partial) return result;

  // Ground points, non-ground points outside the network's domain, and domain points it was not wanted for.
  Indices rest;
  {
    std::vector<std::uint8_t> in_network(static_cast<std::size_t>(n1), 0);
    for (std::size_t i = 0; i < domain1.size(); ++i) {
      const bool network = !partial || input.wanted[i] == NetworkInput::kWanted || predicted[i];
      if (network) in_network[static_cast<std::size_t>(keep1[static_cast<std::size_t>(domain1[i])])] = 1;
    }
    for (std::int64_t i = 0; i < n1; ++i) {
      if (!in_network[static_cast<std::size_t>(i)]) rest.push_back(i);
    }
  }
  if (compensated) {
    // Static structure moves with the ego motion alone.
    const core::Points g = core::select_rows(pair.pos1, rest);
    const core::Points moved = registration::ego_flow(g, ego);
    for (std::size_t i = 0; i < rest.size(); ++i) result.flow.row(rest[i]) = moved.row(static_cast<Eigen::Index>(i));
  } else if (options.ground_flow == GroundFlow::kRigid) {
    const core::Points from = core::select_rows(pair.pos1, kept_predicted);
    const core::Points to = from + core::select_rows(result.flow, kept_predicted);
    const RigidMotion motion = fit_rigid_motion(from, to);
    const core::Points g = core::select_rows(pair.pos1, rest);
    const core::Points moved = motion.apply(g);
    for (std::size_t i = 0; i < rest.size(); ++i) {
      result.flow.row(rest[i]) = moved.row(static_cast<Eigen::Index>(i)) - g.row(static_cast<Eigen::Index>(i));
    }
  }
  for (std::int64_t g : rest) result.predicted[static_cast<std::size_t>(g)] = 1;
  return result;
}

}  // namespace sceneflow::infer
