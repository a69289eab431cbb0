#include "sceneflow/infer/test_time.hpp"

#include <torch/optim/adam.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "sceneflow/core/error.hpp"

namespace sceneflow::infer {

namespace {

// [B,n,3] from B index lists into `points`, each list's points shifted by its own offset.
at::Tensor gather(const core::Points& points, const std::vector<data::Indices>& rows,
                  const std::vector<Eigen::Vector3f>& offsets) {
  const auto b = static_cast<std::int64_t>(rows.size());
  const auto n = static_cast<std::int64_t>(rows.front().size());
  at::Tensor out = at::empty({b, n, 3}, at::kFloat);
  float* dst = out.data_ptr<float>();
  for (std::size_t k = 0; k < rows.size(); ++k) {
    for (std::int64_t i : rows[k]) {
      const Eigen::Vector3f p = points.row(i).transpose() + offsets[k];
      *dst++ = p.x();
      *dst++ = p.y();
      *dst++ = p.z();
    }
  }
  return out;
}

}  // namespace

void TestTimeOptions::validate(const std::string& prefix) const {
  if (steps < 0) throw core::ConfigError(prefix + ".steps", "must be >= 0, got " + std::to_string(steps));
  if (!(lr > 0) || !std::isfinite(lr)) throw core::ConfigError(prefix + ".lr", "must be a positive number");
  if (batch_size < 1) {
    throw core::ConfigError(prefix + ".batch_size", "must be >= 1, got " + std::to_string(batch_size));
  }
  loss.validate(prefix);
}

nn::FlowNet3D copy_model(const nn::FlowNet3D& model) {
  nn::FlowNet3D copy(model->options());
  at::NoGradGuard no_grad;
  const auto params = model->named_parameters(true);
  for (auto& p : copy->named_parameters(true)) p.value().copy_(params[p.key()]);
  const auto buffers = model->named_buffers(true);
  for (auto& b : copy->named_buffers(true)) b.value().copy_(buffers[b.key()]);
  return copy;
}

FlowPrediction predict_flow_test_time(const nn::FlowNet3D& model, const core::FramePair& pair,
                                      const InferenceOptions& options, const TestTimeOptions& tto,
                                      TestTimeStats* stats) {
  tto.validate();
  const NetworkInput input = network_input(pair, options);
  nn::FlowNet3D net = copy_model(model);
  const c10::Device device(options.device);
  net->to(device);
  net->eval();  // running batch-norm statistics, gradients on

  const std::int64_t n = options.num_points;
  const std::int64_t n1 = input.pos1.rows(), n2 = input.pos2.rows();
  std::mt19937_64 rng(tto.seed);
  std::uniform_int_distribution<std::int64_t> seed_point(0, n1 - 1);
  torch::optim::Adam adam(net->parameters(), torch::optim::AdamOptions(tto.lr));
  // Colours (with options.features color) follow their points; the cycle's reverse pass targets frame 1.
  at::Tensor color1, color2, pos2;
  const losses::FlowFunction flow = [&](const at::Tensor& from, const at::Tensor& to) {
    return net->forward(from, to, color1, losses::target_features(to, pos2, color1, color2));
  };
  bool diverged = false;
  for (std::int64_t step = 0; step < tto.steps && !diverged; ++step) {
    std::vector<data::Indices> rows1, rows2;
    std::vector<Eigen::Vector3f> offsets;
    for (std::int64_t k = 0; k < tto.batch_size; ++k) {
      if (options.protocol == Protocol::kPatches) {
        const Eigen::Vector3f centre = input.pos1.row(seed_point(rng)).transpose();
        rows1.push_back(data::nearest_indices(input.pos1, centre, n));
        rows2.push_back(data::nearest_indices(input.pos2, centre, n));
        offsets.push_back(-data::centroid(core::select_rows(input.pos1, rows1.back())));
      } else {
        rows1.push_back(data::random_subsample(n1, n, rng));
        rows2.push_back(data::random_subsample(n2, n, rng));
        offsets.push_back(Eigen::Vector3f::Zero());
      }
    }
    const at::Tensor pos1 = gather(input.pos1, rows1, offsets).to(device);
    pos2 = gather(input.pos2, rows2, offsets).to(device);
    if (input.color1) {
      const std::vector<Eigen::Vector3f> none(offsets.size(), Eigen::Vector3f::Zero());
      color1 = gather(*input.color1, rows1, none).to(device);
      color2 = gather(*input.color2, rows2, none).to(device);
    }
    adam.zero_grad();
    const losses::SelfSupervisedLoss loss = losses::self_supervised_loss(flow, pos1, pos2, tto.loss);
    const double value = loss.total.item<double>();
    diverged = !std::isfinite(value);
    if (diverged) break;
    loss.total.backward();
    adam.step();
    if (stats) {
      if (step == 0) stats->first_loss = value;
      stats->last_loss = value;
    }
  }
  if (stats) stats->diverged = diverged;
  if (diverged) net = copy_model(model);  // the network as it came, rather than weights that give NaN
  return predict_flow(net, pair, input, options);
}

}  // namespace sceneflow::infer
