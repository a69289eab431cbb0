#include "sceneflow/infer/nsfp.hpp"

#include <ATen/ATen.h>
#include <ATen/CPUGeneratorImpl.h>
#include <torch/nn/modules/activation.h>
#include <torch/nn/modules/container/sequential.h>
#include <torch/nn/modules/linear.h>
#include <torch/optim/adam.h>

#include <cmath>
#include <limits>

#include "sceneflow/core/error.hpp"
#include "sceneflow/registration/point_index.hpp"

namespace sceneflow::infer {

namespace {

// The MLP, its weights drawn as torch.nn.Linear's defaults (U(−1/√fan_in, 1/√fan_in) for weights and biases)
// from a generator of its own, so that the global torch seed is left alone.
torch::nn::Sequential make_mlp(const NsfpOptions& o, at::Generator& generator) {
  torch::nn::Sequential mlp;
  std::int64_t in = 3;
  for (std::int64_t l = 0; l < o.hidden_layers; ++l) {
    mlp->push_back(torch::nn::Linear(in, o.width));
    mlp->push_back(torch::nn::ReLU());
    in = o.width;
  }
  mlp->push_back(torch::nn::Linear(in, 3));
  at::NoGradGuard no_grad;
  for (auto& module : mlp->modules(false)) {
    if (auto* linear = module->as<torch::nn::LinearImpl>()) {
      const double bound = 1.0 / std::sqrt(static_cast<double>(linear->weight.size(1)));
      linear->weight.uniform_(-bound, bound, generator);
      linear->bias.uniform_(-bound, bound, generator);
    }
  }
  return mlp;
}

core::Points to_points(const at::Tensor& t) {
  const at::Tensor c = t.detach().to(at::kFloat).contiguous();
  core::Points p(c.size(0), 3);
  std::copy_n(c.data_ptr<float>(), c.numel(), p.data());
  return p;
}

// Row indices of the nearest point of `index` for every row of `query`, and whether it lies within the
// truncation distance.
void nearest(const registration::PointIndex& index, const core::Points& query, float truncate_dist2,
             std::vector<std::int64_t>& rows, std::vector<float>& keep) {
  const auto n = static_cast<std::size_t>(query.rows());
  rows.resize(n);
  keep.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const float q[3] = {query(static_cast<Eigen::Index>(i), 0), query(static_cast<Eigen::Index>(i), 1),
                        query(static_cast<Eigen::Index>(i), 2)};
    const registration::PointIndex::Neighbour nb = index.nearest(q);
    rows[i] = nb.index;
    keep[i] = nb.dist2 < truncate_dist2 ? 1.0f : 0.0f;
  }
}

at::Tensor long_tensor(std::vector<std::int64_t>& v) {
  return at::from_blob(v.data(), {static_cast<std::int64_t>(v.size())}, at::kLong).clone();
}
at::Tensor float_tensor(std::vector<float>& v) {
  return at::from_blob(v.data(), {static_cast<std::int64_t>(v.size())}, at::kFloat).clone();
}

// Truncated Chamfer distance between the moving cloud `a` [N,3] (with gradients) and the fixed `b` [M,3],
// whose kd-tree is `b_index`: mean over a of the squared distance to b plus mean over b of that to a.
at::Tensor truncated_chamfer(const at::Tensor& a, const at::Tensor& b, const registration::PointIndex& b_index,
                             float truncate_dist2) {
  const core::Points a_points = to_points(a);
  const registration::PointIndex a_index(a_points);
  std::vector<std::int64_t> rows;
  std::vector<float> keep;
  nearest(b_index, a_points, truncate_dist2, rows, keep);
  const at::Tensor a_to_b = ((a - b.index_select(0, long_tensor(rows))).pow(2).sum(1) * float_tensor(keep)).mean();
  nearest(a_index, b_index.points(), truncate_dist2, rows, keep);
  const at::Tensor b_to_a = ((b - a.index_select(0, long_tensor(rows))).pow(2).sum(1) * float_tensor(keep)).mean();
  return a_to_b + b_to_a;
}

at::Tensor to_tensor(const core::Points& p) {
  return at::from_blob(const_cast<float*>(p.data()), {p.rows(), 3}, at::kFloat).clone();
}

}  // namespace

void NsfpOptions::validate(const std::string& prefix) const {
  if (hidden_layers < 1) throw core::ConfigError(prefix + ".hidden_layers", "must be >= 1");
  if (width < 1) throw core::ConfigError(prefix + ".width", "must be >= 1");
  if (!(lr > 0) || !std::isfinite(lr)) throw core::ConfigError(prefix + ".lr", "must be a positive number");
  if (max_iterations < 1) throw core::ConfigError(prefix + ".max_iterations", "must be >= 1");
  if (patience < 1) throw core::ConfigError(prefix + ".patience", "must be >= 1");
  if (!(min_delta >= 0)) throw core::ConfigError(prefix + ".min_delta", "must be >= 0");
  if (!(truncate_dist2 > 0)) throw core::ConfigError(prefix + ".truncate_dist2", "must be positive");
}

core::Points nsfp_flow(const core::Points& pos1, const core::Points& pos2, const NsfpOptions& o, NsfpStats* stats) {
  o.validate();
  if (pos1.rows() == 0 || pos2.rows() == 0) throw core::Error("nsfp: a frame of the pair is empty");
  at::Generator generator = at::make_generator<at::CPUGeneratorImpl>(o.seed);
  torch::nn::Sequential forward_net = make_mlp(o, generator);
  torch::nn::Sequential backward_net = make_mlp(o, generator);
  std::vector<at::Tensor> parameters = forward_net->parameters();
  if (o.backward_flow) {
    for (const at::Tensor& p : backward_net->parameters()) parameters.push_back(p);
  }
  torch::optim::Adam adam(parameters, torch::optim::AdamOptions(o.lr));

  const at::Tensor p1 = to_tensor(pos1), p2 = to_tensor(pos2);
  const registration::PointIndex index1(pos1), index2(pos2);
  core::Points best_flow = core::Points::Zero(pos1.rows(), 3);
  double best_loss = std::numeric_limits<double>::infinity();
  double reference = std::numeric_limits<double>::infinity();  // early stopping: best by min_delta
  std::int64_t best_iteration = 0, stale = 0, iteration = 0;
  for (; iteration < o.max_iterations; ++iteration) {
    adam.zero_grad();
    const at::Tensor flow = forward_net->forward(p1);
    const at::Tensor moved = p1 + flow;
    at::Tensor loss = truncated_chamfer(moved, p2, index2, o.truncate_dist2);
    if (o.backward_flow) {
      const at::Tensor back = moved - backward_net->forward(moved);
      loss = loss + truncated_chamfer(back, p1, index1, o.truncate_dist2);
    }
    const double value = loss.item<double>();
    if (!std::isfinite(value)) break;
    if (value <= best_loss) {
      best_loss = value;
      best_flow = to_points(flow);
      best_iteration = iteration;
    }
    if (value < reference - o.min_delta) {
      reference = value;
      stale = 0;
    } else if (++stale >= o.patience) {
      ++iteration;
      break;
    }
    loss.backward();
    adam.step();
  }
  if (stats) *stats = {iteration, best_iteration, std::isfinite(best_loss) ? best_loss : 0.0};
  return best_flow;
}

}  // namespace sceneflow::infer
