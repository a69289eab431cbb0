#include "sceneflow/infer/predict.hpp"

#include <ATen/ATen.h>
#include <c10/core/Device.h>
#include <torch/csrc/autograd/grad_mode.h>

#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <random>

#include "sceneflow/core/error.hpp"
#include "sceneflow/ops/point_ops.hpp"

namespace sceneflow::infer {

Protocol parse_protocol(const std::string& text, const std::string& key) {
  if (text == "interpolate") return Protocol::kInterpolate;
  if (text == "chunks") return Protocol::kChunks;
  if (text == "chunks-all") return Protocol::kChunksAll;
  throw core::ConfigError(key, "unknown protocol '" + text + "' (expected interpolate, chunks or chunks-all)");
}

std::string to_string(Protocol protocol) {
  switch (protocol) {
    case Protocol::kInterpolate: return "interpolate";
    case Protocol::kChunks: return "chunks";
    case Protocol::kChunksAll: return "chunks-all";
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

core::Points RigidMotion::apply(const core::Points& points) const {
  return ((points * rotation.transpose()).rowwise() + translation.transpose()).eval();
}

RigidMotion fit_rigid_motion(const core::Points& from, const core::Points& to) {
  if (from.rows() != to.rows()) throw core::Error("rigid fit: point counts differ");
  RigidMotion motion;
  if (from.rows() == 0) return motion;
  const Eigen::Vector3d mean_from = from.cast<double>().colwise().mean().transpose();
  const Eigen::Vector3d mean_to = to.cast<double>().colwise().mean().transpose();
  if (from.rows() < 3) {
    motion.translation = (mean_to - mean_from).cast<float>();
    return motion;
  }
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (Eigen::Index i = 0; i < from.rows(); ++i) {
    cov += (from.row(i).transpose().cast<double>() - mean_from) *
           (to.row(i).transpose().cast<double>() - mean_to).transpose();
  }
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(cov, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  d(2, 2) = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0 ? -1.0 : 1.0;  // no reflections
  const Eigen::Matrix3d r = svd.matrixV() * d * svd.matrixU().transpose();
  motion.rotation = r.cast<float>();
  motion.translation = (mean_to - r * mean_from).cast<float>();
  return motion;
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

at::Tensor run_model(nn::FlowNet3D& model, const at::Tensor& pos1, const at::Tensor& pos2, const c10::Device& device) {
  return model->forward(pos1.to(device), pos2.to(device)).to(at::kCPU).contiguous();
}

// Flow of the frame-1 points of (pos1, pos2), both already centred and free of ground.
void predict_centred(nn::FlowNet3D& model, const core::Points& pos1, const core::Points& pos2,
                     const InferenceOptions& options, core::Points& flow, std::vector<std::uint8_t>& predicted) {
  const std::int64_t n = options.num_points;
  const c10::Device device(options.device);
  const std::int64_t n1 = pos1.rows(), n2 = pos2.rows();
  flow = core::Points::Zero(n1, 3);
  predicted.assign(static_cast<std::size_t>(n1), 0);

  if (options.protocol == Protocol::kInterpolate) {
    std::mt19937_64 rng(options.seed);
    const Indices idx1 = sample(pos1, n, options.sampling, rng);
    const Indices idx2 = sample(pos2, n, options.sampling, rng);
    const at::Tensor sampled1 = gather_windows(pos1, {idx1});
    const at::Tensor sampled_flow = run_model(model, sampled1, gather_windows(pos2, {idx2}), device);
    const at::Tensor full = ops::three_interpolate(to_tensor(pos1).unsqueeze(0), sampled1, sampled_flow);
    std::copy_n(full.data_ptr<float>(), n1 * 3, flow.data());
    std::fill(predicted.begin(), predicted.end(), 1);
    return;
  }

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
    const at::Tensor out = run_model(model, gather_windows(pos1, w1), gather_windows(pos2, w2), device);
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

}  // namespace

FlowPrediction predict_flow(nn::FlowNet3D& model, const core::FramePair& pair, const InferenceOptions& options) {
  if (pair.pos1.rows() == 0 || pair.pos2.rows() == 0) throw core::Error("inference: a frame of the pair is empty");
  if (options.num_points <= 0) throw core::ConfigError("num_points", "must be positive");
  model->eval();
  at::NoGradGuard no_grad;
  model->to(c10::Device(options.device));

  const auto find = [](const auto& labels) {
    const auto it = labels.find("ground");
    return it == labels.end() ? nullptr : &it->second;
  };
  const data::Indices keep1 = data::non_ground(pair.pos1, options.ground, find(pair.labels));
  const data::Indices keep2 = data::non_ground(pair.pos2, options.ground, find(pair.labels2));
  if (keep1.empty() || keep2.empty()) throw core::Error("inference: no points left after ground removal");
  core::Points pos1 = core::select_rows(pair.pos1, keep1);
  core::Points pos2 = core::select_rows(pair.pos2, keep2);
  const Eigen::Vector3f offset = -data::centroid(pos1);
  data::translate(pos1, offset);
  data::translate(pos2, offset);

  core::Points flow;
  std::vector<std::uint8_t> predicted;
  predict_centred(model, pos1, pos2, options, flow, predicted);

  FlowPrediction result;
  const std::int64_t n1 = pair.pos1.rows();
  result.flow = core::Points::Zero(n1, 3);
  result.predicted.assign(static_cast<std::size_t>(n1), 0);
  result.ground.assign(static_cast<std::size_t>(n1), 1);
  Indices kept_predicted;
  for (std::size_t i = 0; i < keep1.size(); ++i) {
    const auto p = static_cast<std::size_t>(keep1[i]);
    result.ground[p] = 0;
    result.predicted[p] = predicted[i];
    result.flow.row(static_cast<Eigen::Index>(p)) = flow.row(static_cast<Eigen::Index>(i));
    if (predicted[i]) kept_predicted.push_back(keep1[i]);
  }
  if (keep1.size() == static_cast<std::size_t>(n1)) return result;

  Indices ground;
  for (std::int64_t i = 0; i < n1; ++i) {
    if (result.ground[static_cast<std::size_t>(i)]) ground.push_back(i);
  }
  if (options.ground_flow == GroundFlow::kRigid) {
    const core::Points from = core::select_rows(pair.pos1, kept_predicted);
    const core::Points to = from + core::select_rows(result.flow, kept_predicted);
    const RigidMotion motion = fit_rigid_motion(from, to);
    const core::Points g = core::select_rows(pair.pos1, ground);
    const core::Points moved = motion.apply(g);
    for (std::size_t i = 0; i < ground.size(); ++i) {
      result.flow.row(ground[i]) = moved.row(static_cast<Eigen::Index>(i)) - g.row(static_cast<Eigen::Index>(i));
    }
  }
  for (std::int64_t g : ground) result.predicted[static_cast<std::size_t>(g)] = 1;
  return result;
}

}  // namespace sceneflow::infer
