#include "sceneflow/infer/nsfp.hpp"

#include <gtest/gtest.h>

#include <random>

#include "sceneflow/core/error.hpp"
#include "sceneflow/metrics/flow_metrics.hpp"

namespace sceneflow::infer {
namespace {

// Points on the surfaces of six spheres of radius 0.5 m: every direction of motion is observable.
core::Points surfaces(std::int64_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> g(0.f, 1.f);
  const Eigen::RowVector3f centres[6] = {{0, 0, 0}, {2, 0, 0}, {0, 2, 0}, {-2, 0, 0.5}, {0, -2, 0.5}, {2, 2, 1}};
  core::Points p(n, 3);
  for (std::int64_t i = 0; i < n; ++i) {
    Eigen::RowVector3f d(g(rng), g(rng), g(rng));
    p.row(i) = centres[i % 6] + 0.5f * d.normalized();
  }
  return p;
}

TEST(Nsfp, RecoversARigidTranslation) {
  const core::Points pos1 = surfaces(300, 1);
  core::Points pos2 = pos1;
  pos2.col(0).array() += 0.2f;
  core::Points truth(pos1.rows(), 3);
  truth.rowwise() = Eigen::RowVector3f(0.2f, 0.f, 0.f);
  NsfpOptions o;  // a smaller MLP than the published one keeps the test short
  o.width = 64;
  o.hidden_layers = 4;
  o.max_iterations = 500;
  NsfpStats stats;
  const core::Points flow = nsfp_flow(pos1, pos2, o, &stats);
  const double epe = metrics::flow_error_sums(flow, truth).epe();
  EXPECT_LT(epe, 0.01) << stats.iterations << " iterations";
  EXPECT_LT(epe, 0.5 * metrics::flow_error_sums(core::Points::Zero(pos1.rows(), 3), truth).epe());
  EXPECT_LE(stats.best_iteration, stats.iterations);
  EXPECT_GT(stats.best_loss, 0.0);
}

TEST(Nsfp, StopsEarlyOnceTheLossStallsAndIsDeterministic) {
  const core::Points pos1 = surfaces(150, 3);
  const core::Points pos2 = pos1;  // nothing to fit beyond the initial noise of the MLP
  NsfpOptions o;
  o.max_iterations = 5000;
  o.patience = 20;
  o.backward_flow = false;
  NsfpStats a, b;
  const core::Points f1 = nsfp_flow(pos1, pos2, o, &a);
  const core::Points f2 = nsfp_flow(pos1, pos2, o, &b);
  EXPECT_LT(a.iterations, o.max_iterations);
  EXPECT_EQ(a.iterations, b.iterations);
  EXPECT_EQ((f1 - f2).cwiseAbs().maxCoeff(), 0.f);
  EXPECT_LT(f1.rowwise().norm().mean(), 0.05f);
}

TEST(Nsfp, RejectsBadOptionsAndEmptyClouds) {
  NsfpOptions o;
  o.width = 0;
  EXPECT_THROW(o.validate(), core::ConfigError);
  o = {};
  o.lr = 0;
  EXPECT_THROW(o.validate(), core::ConfigError);
  EXPECT_THROW(nsfp_flow(core::Points(0, 3), surfaces(10, 1)), core::Error);
}

}  // namespace
}  // namespace sceneflow::infer
