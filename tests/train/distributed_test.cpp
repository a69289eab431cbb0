// Data-parallel pieces on real c10d process groups (Gloo over 127.0.0.1), with the ranks as threads of this test:
// synchronised batch norm against one batch norm over the global batch, the gradient all-reduce, failures that
// must stop a run instead of hanging it, the launcher, and the environment it is configured by.

#include "sceneflow/train/distributed.hpp"

#include <ATen/ATen.h>
#include <ATen/Parallel.h>
#include <gtest/gtest.h>
#include <torch/csrc/autograd/autograd.h>

#include <chrono>
#include <cstdlib>
#include <functional>
#include <future>
#include <string>
#include <thread>
#include <vector>

#include "nn/small_model.hpp"
#include "sceneflow/core/error.hpp"
#include "sceneflow/nn/batch_norm_sync.hpp"
#include "sceneflow/nn/flownet3d.hpp"
#include "sceneflow/nn/shared_mlp.hpp"
#include "sceneflow/train/step_losses.hpp"
#include "support/error_message.hpp"

namespace sceneflow::train {
namespace {

using std::chrono::milliseconds;

// A rendezvous store on a free port, and a way to run one function per rank on its own thread with its own
// Communicator.
class World {
 public:
  explicit World(milliseconds timeout = milliseconds(30000)) : timeout_(timeout), store_(timeout) {}

  DistributedOptions options(int rank, int size) const {
    DistributedOptions o;
    o.rank = rank;
    o.world_size = size;
    o.master_addr = "127.0.0.1";
    o.master_port = store_.port();
    o.rank0_hosts_store = false;
    o.timeout = timeout_;
    return o;
  }

  // Runs body(rank, communicator) on `size` threads; rethrows the first exception.
  void run(int size, const std::function<void(int, const std::shared_ptr<Communicator>&)>& body) const {
    std::vector<std::future<void>> ranks;
    for (int r = 0; r < size; ++r) {
      ranks.push_back(std::async(std::launch::async, [this, r, size, &body] {
        at::set_num_threads(1);
        const auto comm = Communicator::connect(options(r, size));
        body(r, comm);
      }));
    }
    for (auto& f : ranks) f.get();
  }

 private:
  milliseconds timeout_;
  LocalRendezvous store_;
};

double max_abs(const at::Tensor& a, const at::Tensor& b) { return (a - b).abs().max().item<double>(); }

// The reference: a two-layer shared MLP written with ATen's own training-mode batch norm over all rows.
struct ReferenceMlp {
  at::Tensor w0, b0, g0, be0, w1, b1, g1, be1;
  at::Tensor rm0, rv0, rm1, rv1;

  explicit ReferenceMlp(nn::SharedMlpImpl& m) {
    const auto leaf = [](const at::Tensor& t) { return t.detach().clone().requires_grad_(true); };
    w0 = leaf(m.weight(0)), b0 = leaf(m.bias(0)), g0 = leaf(m.bn_weight(0)), be0 = leaf(m.bn_bias(0));
    w1 = leaf(m.weight(1)), b1 = leaf(m.bias(1)), g1 = leaf(m.bn_weight(1)), be1 = leaf(m.bn_bias(1));
    rm0 = m.running_mean(0).clone(), rv0 = m.running_var(0).clone();
    rm1 = m.running_mean(1).clone(), rv1 = m.running_var(1).clone();
  }
  // Layer 1's batch norm output before its ReLU ([R, C1]).
  at::Tensor pre_activation(const at::Tensor& x, double momentum, double eps) {
    const at::Tensor h = at::relu(at::batch_norm(at::linear(x, w0, b0), g0, be0, rm0, rv0, true, momentum, eps, false));
    return at::batch_norm(at::linear(h, w1, b1), g1, be1, rm1, rv1, true, momentum, eps, false);
  }
};

// Always the same MLP (seeded; call from one thread only, the default generator is shared).
nn::SharedMlp make_mlp() {
  at::manual_seed(11);
  nn::SharedMlp mlp(nn::SharedMlpOptions(3, {16, 8}).bn_momentum(0.2).bn_eps(1e-3));
  at::NoGradGuard no_grad;
  for (std::size_t i = 0; i < 2; ++i) {
    mlp->bn_weight(i).uniform_(0.5, 1.5);
    mlp->bn_bias(i).uniform_(-0.2, 0.2);
    mlp->bias(i).uniform_(-0.3, 0.3);
  }
  mlp->train();
  return mlp;
}

TEST(Distributed, SynchronisedBatchNormMatchesOneBatchNormOverTheGlobalBatch) {
  // Two ranks with unequal shares of 512 rows (grouped by 8 for the max-pooling path), data far from zero mean.
  const std::int64_t rows = 512, k = 8;
  const std::vector<std::int64_t> split = {320, 192};
  at::manual_seed(3);
  const at::Tensor x = at::randn({rows, 3}, at::kDouble) * 2.0 + 5.0;
  const at::Tensor weights = at::randn({rows, 8}, at::kDouble);
  const at::Tensor pooled_weights = at::randn({rows / k, 8}, at::kDouble);

  for (const bool pooled : {false, true}) {
    SCOPED_TRACE(pooled ? "batch norm + max pool" : "batch norm + ReLU");
    nn::SharedMlp base = make_mlp();
    base->to(at::kDouble);
    // Reference over all rows in one process.
    ReferenceMlp ref(*base);
    const at::Tensor xr = x.clone().requires_grad_(true);
    at::Tensor y_ref = ref.pre_activation(xr, 0.2, 1e-3);
    at::Tensor loss_ref;
    if (pooled) {
      y_ref = at::relu(std::get<0>(y_ref.view({rows / k, k, 8}).max(1)));
      loss_ref = (y_ref * pooled_weights).sum();
    } else {
      y_ref = at::relu(y_ref);
      loss_ref = (y_ref * weights).sum();
    }
    loss_ref.backward();

    struct RankResult {
      at::Tensor y, dx, dgamma0, dbeta1, dw0, running_mean1, running_var0;
    };
    std::vector<RankResult> results(2);
    std::vector<nn::SharedMlp> mlps = {make_mlp(), make_mlp()};
    World world;
    world.run(2, [&](int r, const std::shared_ptr<Communicator>& comm) {
      nn::SharedMlp& mlp = mlps[static_cast<std::size_t>(r)];
      mlp->to(at::kDouble);
      const std::int64_t begin = r == 0 ? 0 : split[0];
      const at::Tensor xs = x.narrow(0, begin, split[static_cast<std::size_t>(r)]).clone().requires_grad_(true);
      const nn::BatchNormSyncScope scope(comm.get());
      at::Tensor y, loss;
      if (pooled) {
        auto [w, b] = mlp->first_layer_map();
        y = mlp->forward_from_first_linear_max_pool(at::linear(xs, w, b), k);
        loss = (y * pooled_weights.narrow(0, begin / k, xs.size(0) / k)).sum();
      } else {
        y = mlp->forward(xs);
        loss = (y * weights.narrow(0, begin, xs.size(0))).sum();
      }
      loss.backward();
      results[static_cast<std::size_t>(r)] = {y.detach(),
                                              xs.grad(),
                                              mlp->bn_weight(0).grad().clone(),
                                              mlp->bn_bias(1).grad().clone(),
                                              mlp->weight(0).grad().clone(),
                                              mlp->running_mean(1).clone(),
                                              mlp->running_var(0).clone()};
    });
    const at::Tensor y = at::cat({results[0].y, results[1].y});
    const at::Tensor dx = at::cat({results[0].dx, results[1].dx});
    EXPECT_LT(max_abs(y, y_ref.detach()), 1e-10);
    EXPECT_LT(max_abs(dx, xr.grad()), 1e-10);
    // Parameter gradients are per-rank sums; added up they are the global batch's.
    EXPECT_LT(max_abs(results[0].dgamma0 + results[1].dgamma0, ref.g0.grad()), 1e-9);
    EXPECT_LT(max_abs(results[0].dbeta1 + results[1].dbeta1, ref.be1.grad()), 1e-9);
    EXPECT_LT(max_abs(results[0].dw0 + results[1].dw0, ref.w0.grad()), 1e-9);
    // Every rank's running statistics are the global batch's (unbiased variance over all rows).
    for (const auto& r : results) {
      EXPECT_LT(max_abs(r.running_mean1, ref.rm1), 1e-12);
      EXPECT_LT(max_abs(r.running_var0, ref.rv0), 1e-12);
    }
  }
}

TEST(Distributed, GradientReducerSumsEveryRanksGradients) {
  // Three parameters of different sizes in buckets small enough to make several; one never gets a gradient.
  const auto make_params = [] {
    at::manual_seed(21);
    return std::vector<at::Tensor>{at::randn({40, 30}).requires_grad_(true), at::randn({30}).requires_grad_(true),
                                   at::randn({7}).requires_grad_(true), at::randn({5, 5}).requires_grad_(true)};
  };
  at::manual_seed(100);
  const std::vector<at::Tensor> inputs = {at::randn({8, 40}), at::randn({8, 40})};
  const auto loss_of = [&inputs](const std::vector<at::Tensor>& p, int rank) {
    const at::Tensor& data = inputs[static_cast<std::size_t>(rank)];
    return (at::tanh(at::matmul(data, p[0]) + p[1]).pow(2).sum() + p[2].sum() * (rank + 1));
  };
  // Reference: each rank's gradient computed alone, summed.
  std::vector<at::Tensor> expected;
  for (int r = 0; r < 2; ++r) {
    auto p = make_params();
    loss_of(p, r).backward();
    for (std::size_t i = 0; i < 3; ++i) {
      if (r == 0) {
        expected.push_back(p[i].grad().clone());
      } else {
        expected[i] += p[i].grad();
      }
    }
  }
  std::vector<std::vector<at::Tensor>> got(2);
  std::vector<std::int64_t> buckets(2);
  std::vector<std::vector<at::Tensor>> params = {make_params(), make_params()};
  World world;
  world.run(2, [&](int r, const std::shared_ptr<Communicator>& comm) {
    auto& p = params[static_cast<std::size_t>(r)];
    GradientReducer reducer(comm, p, /*bucket_bytes=*/128);
    buckets[static_cast<std::size_t>(r)] = reducer.bucket_count();
    for (int step = 0; step < 2; ++step) {  // the second step checks that the buckets reset
      for (auto& t : p) {
        if (t.grad().defined()) t.mutable_grad().zero_();
      }
      loss_of(p, r).backward();
      reducer.finish();
    }
    for (auto& t : p) got[static_cast<std::size_t>(r)].push_back(t.grad().defined() ? t.grad().clone() : at::Tensor());
  });
  EXPECT_GE(buckets[0], 3);
  for (int r = 0; r < 2; ++r) {
    for (std::size_t i = 0; i < 3; ++i) {
      EXPECT_LT(max_abs(got[static_cast<std::size_t>(r)][i], expected[i]), 1e-5) << "rank " << r << " param " << i;
    }
    // The unused parameter gets a zero gradient on every rank.
    ASSERT_TRUE(got[static_cast<std::size_t>(r)][3].defined());
    EXPECT_EQ(got[static_cast<std::size_t>(r)][3].abs().max().item<double>(), 0.0);
  }
}

// The whole network: a self-supervised step's gradients over a global batch of 4 pairs in one process against the
// all-reduced gradients of 2 ranks with 2 pairs each (shares 1/2, synchronised batch norm). In float64, so that
// what remains is rounding (in float32 the batch-norm backward passes amplify it to ~1e-4 of a gradient).
TEST(Distributed, TwoRanksGetTheGradientOfTheGlobalBatch) {
  at::manual_seed(8);
  const std::int64_t b = 4, n = 64;
  Batch global;
  global.pos1 = (at::rand({b, n, 3}) * 8.0 - 4.0).to(at::kDouble);
  global.pos2 = global.pos1 + at::tensor({0.3, -0.1, 0.0}, at::kDouble) + at::randn({b, n, 3}, at::kDouble) * 0.02;
  global.labeled = at::zeros({b}, at::kBool);
  ObjectiveConfig objective;  // self-supervised: NN + anchored cycle
  const auto gradients = [&](nn::FlowNet3D& model, const Batch& batch) {
    model->train();
    const StepLosses l = compute_losses(model, batch, objective, at::kCPU);
    l.total.backward();
    return l.total.item<double>();
  };
  nn::FlowNet3D reference(test::small_options().init_seed(3));
  std::vector<nn::FlowNet3D> models = {nn::FlowNet3D(test::small_options().init_seed(3)),
                                       nn::FlowNet3D(test::small_options().init_seed(3))};
  for (nn::FlowNet3D* m : {&reference, &models[0], &models[1]}) (*m)->to(at::kDouble);
  const double loss = gradients(reference, global);

  std::vector<double> losses(2);
  World world;
  world.run(2, [&](int r, const std::shared_ptr<Communicator>& comm) {
    nn::FlowNet3D& model = models[static_cast<std::size_t>(r)];
    GradientReducer reducer(comm, model->parameters());
    const nn::BatchNormSyncScope scope(comm.get());
    Batch shard;
    shard.pos1 = global.pos1.narrow(0, 2 * r, 2).contiguous();
    shard.pos2 = global.pos2.narrow(0, 2 * r, 2).contiguous();
    shard.labeled = at::zeros({2}, at::kBool);
    shard.slot_share = 0.5;
    std::vector<double> l = {gradients(model, shard)};
    reducer.finish();
    comm->sum(l);
    losses[static_cast<std::size_t>(r)] = l[0];
  });
  EXPECT_NEAR(losses[0], loss, 1e-12 * loss);
  EXPECT_EQ(losses[0], losses[1]);
  // Relative to each tensor's gradient scale: rounding only (float32 sums in another order).
  const auto ref = reference->named_parameters();
  double worst = 0;
  std::string where;
  for (int r = 0; r < 2; ++r) {
    for (const auto& item : models[static_cast<std::size_t>(r)]->named_parameters()) {
      if (!item.value().requires_grad()) continue;  // biases before batch norm (not trained)
      const at::Tensor& g = item.value().grad();
      const at::Tensor& want = ref[item.key()].grad();
      ASSERT_TRUE(g.defined() && want.defined()) << item.key();
      const double scale = std::max(want.abs().max().item<double>(), 1e-3);
      const double d = (g - want).abs().max().item<double>() / scale;
      if (d > worst) worst = d, where = item.key();
    }
  }
  EXPECT_LT(worst, 1e-9) << where;
  // Both ranks hold the same gradient, bit for bit.
  for (const auto& item : models[0]->named_parameters()) {
    if (!item.value().requires_grad()) continue;
    EXPECT_TRUE(at::equal(item.value().grad(), models[1]->named_parameters()[item.key()].grad())) << item.key();
  }
}

TEST(Distributed, ACollectiveFailsInsteadOfHangingWhenAPeerIsGone) {
  World world(milliseconds(5000));
  const auto started = std::chrono::steady_clock::now();
  std::string message;
  world.run(2, [&](int r, const std::shared_ptr<Communicator>& comm) {
    std::vector<double> v = {1.0, 2.0};
    comm->sum(v);  // both ranks alive: works
    EXPECT_EQ(v[1], 4.0);
    if (r == 1) return;  // rank 1 leaves; its process group goes with it
    try {
      std::this_thread::sleep_for(milliseconds(200));
      comm->sum(v);
    } catch (const core::Error& e) {
      message = e.what();
    }
  });
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  EXPECT_NE(message.find("rank 0 of 2"), std::string::npos) << message;
  EXPECT_NE(message.find("failed"), std::string::npos) << message;
  EXPECT_LT(seconds, 20.0);
}

TEST(Distributed, LauncherStopsEveryRankWhenOneFails) {
  const auto started = std::chrono::steady_clock::now();
  try {
    // Rank 1 fails at once; rank 0 would sleep a minute if nobody stopped it.
    run_local_ranks(2, "/bin/sh", {"-c", "if [ \"$RANK\" = 1 ]; then exit 3; fi; sleep 60"}, milliseconds(10000),
                    std::chrono::seconds(2));
    ADD_FAILURE() << "no error";
  } catch (const core::Error& e) {
    EXPECT_NE(std::string(e.what()).find("rank 1 exited with code 3"), std::string::npos) << e.what();
  }
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count(), 20.0);
  // Every rank sees the environment of torch.distributed's launchers.
  EXPECT_EQ(run_local_ranks(3, "/bin/sh",
                            {"-c",
                             "[ \"$WORLD_SIZE\" = 3 ] && [ \"$LOCAL_RANK\" = \"$RANK\" ] && [ -n \"$MASTER_PORT\" ] "
                             "&& [ \"$MASTER_ADDR\" = 127.0.0.1 ] && [ \"$SCENEFLOW_LAUNCHER_STORE\" = 1 ]"},
                            milliseconds(10000)),
            0);
}

using Vars = std::vector<std::pair<std::string, std::string>>;

class ScopedEnv {
 public:
  explicit ScopedEnv(const std::vector<std::pair<std::string, std::string>>& vars = {}) {
    for (const char* name : {"WORLD_SIZE", "RANK", "MASTER_ADDR", "MASTER_PORT", "SCENEFLOW_LAUNCHER_STORE"}) {
      if (const char* v = std::getenv(name)) saved_.emplace_back(name, v);
      unsetenv(name);
    }
    for (const auto& [name, value] : vars) setenv(name.c_str(), value.c_str(), 1);
  }
  ~ScopedEnv() {
    for (const char* name : {"WORLD_SIZE", "RANK", "MASTER_ADDR", "MASTER_PORT", "SCENEFLOW_LAUNCHER_STORE"}) {
      unsetenv(name);
    }
    for (const auto& [name, value] : saved_) setenv(name.c_str(), value.c_str(), 1);
  }

 private:
  std::vector<std::pair<std::string, std::string>> saved_;
};

TEST(Distributed, EnvironmentIsReadAndCheckedLikeTorchDistributed) {
  {
    const ScopedEnv env;
    const DistributedOptions o = distributed_options_from_environment("");
    EXPECT_EQ(o.world_size, 1);
    EXPECT_EQ(o.rank, 0);
  }
  {
    const ScopedEnv env(
        Vars{{"WORLD_SIZE", "4"}, {"RANK", "2"}, {"MASTER_ADDR", "10.0.0.5"}, {"MASTER_PORT", "29600"}});
    DistributedOptions o = distributed_options_from_environment("");
    EXPECT_EQ(o.world_size, 4);
    EXPECT_EQ(o.rank, 2);
    EXPECT_EQ(o.master_addr, "10.0.0.5");
    EXPECT_EQ(o.master_port, 29600);
    EXPECT_TRUE(o.rank0_hosts_store);
    o = distributed_options_from_environment("node1:1234");
    EXPECT_EQ(o.master_addr, "node1");
    EXPECT_EQ(o.master_port, 1234);
    EXPECT_NE(
        test::message_of<core::ConfigError>([] { distributed_options_from_environment("node1"); }).find("rendezvous"),
        std::string::npos);
  }
  {
    const ScopedEnv env(Vars{{"WORLD_SIZE", "2"}, {"RANK", "2"}});
    EXPECT_NE(test::message_of<core::ConfigError>([] { distributed_options_from_environment(""); }).find("RANK"),
              std::string::npos);
  }
  {
    const ScopedEnv env(Vars{{"WORLD_SIZE", "two"}, {"RANK", "0"}});
    EXPECT_NE(test::message_of<core::ConfigError>([] { distributed_options_from_environment(""); }).find("WORLD_SIZE"),
              std::string::npos);
  }
  {
    const ScopedEnv env(Vars{{"RANK", "0"}});
    EXPECT_NE(test::message_of<core::ConfigError>([] { distributed_options_from_environment(""); }).find("WORLD_SIZE"),
              std::string::npos);
  }
  {
    const ScopedEnv env;
    EXPECT_NE(
        test::message_of<core::ConfigError>([] { distributed_options_from_environment("h:1"); }).find("rendezvous"),
        std::string::npos);
  }
}

}  // namespace
}  // namespace sceneflow::train
