#include "sceneflow/infer/pipeline.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "nn/small_model.hpp"
#include "sceneflow/core/error.hpp"

namespace sceneflow::infer {
namespace {

// `n` points on the surface of the box [lo, hi], each face by its area.
core::Points box_surface(const Eigen::Vector3f& lo, const Eigen::Vector3f& hi, Eigen::Index n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  const Eigen::Vector3f size = hi - lo;
  const float areas[3] = {size.y() * size.z(), size.x() * size.z(), size.x() * size.y()};
  core::Points p(n, 3);
  for (Eigen::Index i = 0; i < n; ++i) {
    const float pick = u(rng) * (areas[0] + areas[1] + areas[2]);
    const int axis = pick < areas[0] ? 0 : pick < areas[0] + areas[1] ? 1 : 2;
    Eigen::Vector3f q(lo.x() + u(rng) * size.x(), lo.y() + u(rng) * size.y(), lo.z() + u(rng) * size.z());
    q(axis) = u(rng) < 0.5f ? lo(axis) : hi(axis);
    p.row(i) = q.transpose();
  }
  return p;
}

// A car driving 1.5 m along x past a wall and a pole, each frame sampled on its own (the wall and the pole densely
// enough for their two samplings to lie within the static score of each other); the sensor still.
struct Street {
  core::FramePair pair;
  Eigen::Index car = 800;  // rows [0, car) of frame 1
};

Street street() {
  Street s;
  const Eigen::Vector3f car_lo(-2.f, -1.f, 0.2f), car_hi(2.f, 1.f, 1.6f), shift(1.5f, 0.f, 0.f);
  const Eigen::Vector3f wall_lo(-4.f, 6.f, 0.f), wall_hi(4.f, 6.3f, 2.f), pole_lo(4.f, -5.f, 0.f), pole_hi(4.3f, -4.7f, 3.f);
  s.pair.pos1.resize(5000, 3);
  s.pair.pos2.resize(5000, 3);
  s.pair.pos1 << box_surface(car_lo, car_hi, 800, 1), box_surface(wall_lo, wall_hi, 4000, 2),
      box_surface(pole_lo, pole_hi, 200, 3);
  s.pair.pos2 << box_surface(car_lo + shift, car_hi + shift, 800, 4), box_surface(wall_lo, wall_hi, 4000, 5),
      box_surface(pole_lo, pole_hi, 200, 6);
  s.pair.ego_motion = Eigen::Matrix4d::Identity();
  return s;
}

nn::FlowNet3D random_model(std::uint64_t seed) {
  nn::FlowNet3D model(test::small_options());
  test::randomize_batch_norm(model, seed);
  model->eval();
  return model;
}

PipelineOptions scoped_options() {
  PipelineOptions o;
  o.inference.protocol = Protocol::kPatches;
  o.inference.num_points = 128;
  o.inference.ego.source = registration::EgoMotion::kPoses;
  o.refine.method = Refinement::kClusters;
  o.refine.clusters.static_score = 0.08;
  o.network_scope = NetworkScope::kUnexplained;
  return o;
}

TEST(Pipeline, TheNetworkRunsOnlyWhereTheEgoMotionLeavesAClusterUnexplained) {
  nn::FlowNet3D model = random_model(3);
  const Street s = street();
  PipelineOptions everywhere_options = scoped_options();
  everywhere_options.network_scope = NetworkScope::kEverywhere;
  const FlowPrediction scoped = Pipeline(scoped_options(), &model).run(s.pair);
  const FlowPrediction everywhere = Pipeline(everywhere_options, &model).run(s.pair);
  // The car is the network's; the wall and the pole, which the still sensor explains, are not, and keep the ego
  // motion (zero here) in both pipelines: the refinement gives it to them whatever the network says.
  for (Eigen::Index i = 0; i < s.pair.pos1.rows(); ++i) {
    const auto k = static_cast<std::size_t>(i);
    EXPECT_EQ(scoped.from_network[k], i < s.car ? 1 : 0) << "point " << i;
    EXPECT_EQ(everywhere.from_network[k], 1);
    if (i >= s.car) {
      EXPECT_EQ(scoped.flow.row(i).cwiseAbs().maxCoeff(), 0.f) << "point " << i;
      EXPECT_EQ(everywhere.flow.row(i).cwiseAbs().maxCoeff(), 0.f) << "point " << i;
    }
  }
  // And the car gets its motion (the clusters' search, from whatever the random network said).
  const core::Points car = scoped.flow.topRows(s.car);
  EXPECT_LT((car.rowwise() - Eigen::RowVector3f(1.5f, 0.f, 0.f)).rowwise().norm().mean(), 0.1);
}

// The whole against its stages run one by one: the rigid ego flow refined without a network, the network's flow
// refined with one.
TEST(Pipeline, RunsItsStagesInTurn) {
  nn::FlowNet3D model = random_model(4);
  const Street s = street();
  PipelineOptions o = scoped_options();
  o.network_scope = NetworkScope::kEverywhere;
  o.refine.clusters.max_registered_points = 300;
  const FlowPrediction rigid_whole = Pipeline(o).run(s.pair);
  FlowPrediction rigid_stages = predict_rigid(s.pair, o.inference.ground, o.inference.ego);
  refine_prediction(s.pair, rigid_stages, o.inference.ground, o.refine);
  EXPECT_EQ((rigid_whole.flow - rigid_stages.flow).cwiseAbs().maxCoeff(), 0.f);
  EXPECT_EQ(rigid_whole.ground, rigid_stages.ground);
  const FlowPrediction network_whole = Pipeline(o, &model).run(s.pair);
  FlowPrediction network_stages = predict_flow(model, s.pair, o.inference);
  refine_prediction(s.pair, network_stages, o.inference.ground, o.refine);
  EXPECT_EQ((network_whole.flow - network_stages.flow).cwiseAbs().maxCoeff(), 0.f);
  EXPECT_EQ(network_whole.from_network, network_stages.from_network);
}

TEST(Pipeline, TheUnexplainedScopeRefusesAPipelineWithoutItsParts) {
  nn::FlowNet3D model(test::small_options());
  EXPECT_NO_THROW(Pipeline(scoped_options(), &model));
  EXPECT_THROW(Pipeline(scoped_options(), nullptr), core::ConfigError);
  PipelineOptions o = scoped_options();
  o.inference.ego.source = registration::EgoMotion::kNone;
  EXPECT_THROW(Pipeline(o, &model), core::ConfigError);
  o = scoped_options();
  o.inference.protocol = Protocol::kInterpolate;
  EXPECT_THROW(Pipeline(o, &model), core::ConfigError);
  o = scoped_options();
  o.refine.method = Refinement::kRigid;
  EXPECT_THROW(Pipeline(o, &model), core::ConfigError);
  o = scoped_options();
  o.refine.clusters.static_score = 0;
  EXPECT_THROW(Pipeline(o, &model), core::ConfigError);
  EXPECT_EQ(parse_network_scope("unexplained"), NetworkScope::kUnexplained);
  EXPECT_EQ(to_string(parse_network_scope("everywhere")), "everywhere");
  EXPECT_THROW(parse_network_scope("moving"), core::ConfigError);
}

}  // namespace
}  // namespace sceneflow::infer
