#include "sceneflow/eval/bucketed.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "sceneflow/eval/evaluate.hpp"
#include "sceneflow/sim/world.hpp"

namespace sceneflow::eval {
namespace {

// Argoverse 2 category indices (alphabetical order of the names).
constexpr std::int32_t kBackground = -1;
constexpr std::int32_t kBollard = 4;
constexpr std::int32_t kPedestrian = 16;
constexpr std::int32_t kRegularVehicle = 18;
constexpr std::int32_t kBicyclist = 3;
constexpr std::int32_t kBus = 6;

struct Point {
  float x, y;
  std::int32_t category;
  float speed;  // m per sweep along +y on top of the ego flow
  float error;  // m of prediction error along +z
  bool scored = true;
};

// The sensor drives 1 m along +x between the sweeps, so a static point flows by (-1, 0, 0).
struct Scene {
  core::FramePair pair;
  core::Points truth_flow, predicted, ego_flow;
  std::vector<std::uint8_t> scored;
};

Scene make_scene(const std::vector<Point>& points, double dt = 0.1) {
  Scene s;
  const auto n = static_cast<Eigen::Index>(points.size());
  s.pair.pos1.resize(n, 3);
  s.truth_flow.resize(n, 3);
  s.predicted.resize(n, 3);
  s.ego_flow.resize(n, 3);
  auto& category = s.pair.labels["av2_category"];
  for (Eigen::Index i = 0; i < n; ++i) {
    const Point& p = points[static_cast<std::size_t>(i)];
    s.pair.pos1.row(i) << p.x, p.y, 0.5f;
    s.ego_flow.row(i) << -1.f, 0.f, 0.f;
    s.truth_flow.row(i) << -1.f, p.speed, 0.f;
    s.predicted.row(i) = s.truth_flow.row(i) + Eigen::RowVector3f(0.f, 0.f, p.error);
    category.push_back(p.category);
    s.scored.push_back(p.scored ? 1 : 0);
  }
  s.pair.pos2 = s.pair.pos1 + s.truth_flow;
  s.pair.flow = s.truth_flow;
  Eigen::Matrix4d ego = Eigen::Matrix4d::Identity();
  ego(0, 3) = -1.0;
  s.pair.ego_motion = ego;
  s.pair.dt = dt;
  return s;
}

const std::vector<Point> kMixed = {
    {5.f, 1.f, kRegularVehicle, 0.02f, 0.01f},   {6.f, 1.f, kRegularVehicle, 0.09f, 0.03f},
    {7.f, 1.f, kRegularVehicle, 0.11f, 0.06f},   {8.f, 1.f, kRegularVehicle, 2.5f, 0.5f},
    {-4.f, 3.f, kPedestrian, 0.3f, 0.3f},        {1.f, -9.f, kBackground, 0.f, 0.004f},
    {2.f, -9.f, kBackground, 0.f, 0.002f},       {3.f, 3.f, kBicyclist, 0.7f, 0.0f},
    {9.f, 9.f, kBus, 0.45f, 0.45f},              {10.f, 10.f, kBollard, 1.0f, 9.f},  // not scored: a road sign
    {36.f, 0.f, kRegularVehicle, 1.0f, 9.f},     // outside |x| < 35 m
    {0.f, -35.f, kPedestrian, 1.0f, 9.f},        // on the edge: |y| < 35 m is strict
    {4.f, 4.f, kRegularVehicle, 1.0f, 9.f, false},  // ground or not predicted
};

TEST(Bucketed, EdgesAreTheChallengesFiftyBucketsToTwoMetres) {
  const std::vector<double> e = BucketedOptions{}.edges();
  ASSERT_EQ(e.size(), 51u);
  EXPECT_DOUBLE_EQ(e[0], 0.0);
  EXPECT_DOUBLE_EQ(e[1], 0.04);
  EXPECT_DOUBLE_EQ(e.back(), 2.0);
}

TEST(Bucketed, HandComputedBuckets) {
  const Scene s = make_scene(kMixed);
  const auto sums = bucketed_sums(s.pair, s.predicted, s.scored);
  ASSERT_TRUE(sums);
  // CAR: 0.02 is static (error 0.01); 0.09 and 0.11 share [0.08, 0.12): mean error 0.045 over mean speed 0.10;
  // 2.5 is in the open bucket: 0.5 / 2.5.
  EXPECT_NEAR(sums->static_epe(MetaClass::kCar), 0.01, 1e-4);
  EXPECT_NEAR(sums->dynamic_normalized(MetaClass::kCar), (0.45 + 0.2) / 2, 1e-4);
  EXPECT_EQ(sums->points(MetaClass::kCar), 4);
  EXPECT_EQ(sums->dynamic_points(MetaClass::kCar), 3);
  EXPECT_NEAR(sums->dynamic_normalized(MetaClass::kPedestrian), 1.0, 1e-4);
  EXPECT_NEAR(sums->dynamic_normalized(MetaClass::kWheeledVru), 0.0, 1e-4);
  EXPECT_NEAR(sums->dynamic_normalized(MetaClass::kOtherVehicles), 1.0, 1e-4);
  EXPECT_TRUE(std::isnan(sums->dynamic_normalized(MetaClass::kBackground)));
  EXPECT_NEAR(sums->static_epe(MetaClass::kBackground), 0.003, 1e-4);
  EXPECT_TRUE(std::isnan(sums->static_epe(MetaClass::kPedestrian)));
  EXPECT_NEAR(sums->mean_dynamic(), (0.325 + 1.0 + 0.0 + 1.0) / 4, 1e-4);
  EXPECT_EQ(sums->points(MetaClass::kPedestrian), 1);  // the one on |y| = 35 m is out
  // Per-class three-way: CAR's dynamic points (>= 0.05) have errors 0.03, 0.06 and 0.5.
  EXPECT_NEAR(sums->three_way_epe(MetaClass::kCar, true), (0.03 + 0.06 + 0.5) / 3, 1e-4);
  EXPECT_NEAR(sums->three_way_epe(MetaClass::kCar, false), 0.01, 1e-4);
}

TEST(Bucketed, ZeroResidualFlowScoresExactlyOneOnEveryDynamicClass) {
  const Scene s = make_scene(kMixed);
  const auto sums = bucketed_sums(s.pair, s.ego_flow, s.scored);
  ASSERT_TRUE(sums);
  for (MetaClass c : {MetaClass::kCar, MetaClass::kOtherVehicles, MetaClass::kPedestrian, MetaClass::kWheeledVru}) {
    EXPECT_NEAR(sums->dynamic_normalized(c), 1.0, 1e-5) << to_string(c);
  }
  EXPECT_NEAR(sums->mean_dynamic(), 1.0, 1e-5);
}

TEST(Bucketed, PerfectFlowScoresZero) {
  const Scene s = make_scene(kMixed);
  const auto sums = bucketed_sums(s.pair, s.truth_flow, s.scored);
  ASSERT_TRUE(sums);
  EXPECT_EQ(sums->mean_dynamic(), 0.0);
  EXPECT_EQ(sums->mean_static(), 0.0);
}

TEST(Bucketed, SpeedsAreMetresPerTenthOfASecond) {
  // At dt = 0.05 s the 0.02 m car point moves 0.04 m per 0.1 s: dynamic, and its error counts double.
  const Scene s = make_scene({{5.f, 1.f, kRegularVehicle, 0.021f, 0.01f}}, 0.05);
  const auto sums = bucketed_sums(s.pair, s.predicted, s.scored);
  ASSERT_TRUE(sums);
  EXPECT_EQ(sums->dynamic_points(MetaClass::kCar), 1);
  EXPECT_NEAR(sums->dynamic_normalized(MetaClass::kCar), 0.01 / 0.021, 1e-5);
}

TEST(Bucketed, SumsOverScenesArePointWeighted) {
  const Scene a = make_scene({{5.f, 1.f, kRegularVehicle, 0.10f, 0.02f}});
  const Scene b = make_scene({{5.f, 1.f, kRegularVehicle, 0.09f, 0.07f}, {6.f, 1.f, kRegularVehicle, 0.11f, 0.0f}});
  BucketedSums total;
  total.add(*bucketed_sums(a.pair, a.predicted, a.scored));
  total.add(*bucketed_sums(b.pair, b.predicted, b.scored));
  // One bucket [0.08, 0.12): mean error 0.03 over mean speed 0.10.
  EXPECT_NEAR(total.dynamic_normalized(MetaClass::kCar), 0.3, 1e-4);
}

TEST(Bucketed, SimulatorClassesMapToMetaClasses) {
  EXPECT_EQ(simulator_meta_class(static_cast<std::int32_t>(sim::SemanticClass::kCar)), MetaClass::kCar);
  EXPECT_EQ(simulator_meta_class(static_cast<std::int32_t>(sim::SemanticClass::kVan)), MetaClass::kOtherVehicles);
  EXPECT_EQ(simulator_meta_class(static_cast<std::int32_t>(sim::SemanticClass::kPedestrian)), MetaClass::kPedestrian);
  EXPECT_EQ(simulator_meta_class(static_cast<std::int32_t>(sim::SemanticClass::kCyclist)), MetaClass::kWheeledVru);
  EXPECT_EQ(simulator_meta_class(static_cast<std::int32_t>(sim::SemanticClass::kBuilding)), MetaClass::kBackground);
  EXPECT_FALSE(simulator_meta_class(static_cast<std::int32_t>(sim::SemanticClass::kFlyingObject)));
}

TEST(Bucketed, Av2CategoriesFollowTheChallengesLists) {
  ASSERT_EQ(av2_category_names().size(), 30u);
  EXPECT_EQ(av2_category_names()[static_cast<std::size_t>(kRegularVehicle)], "REGULAR_VEHICLE");
  EXPECT_EQ(av2_category_names()[static_cast<std::size_t>(kPedestrian)], "PEDESTRIAN");
  EXPECT_EQ(av2_meta_class(kBus), MetaClass::kOtherVehicles);
  EXPECT_EQ(av2_meta_class(kBicyclist), MetaClass::kWheeledVru);
  EXPECT_EQ(av2_meta_class(-1), MetaClass::kBackground);
  EXPECT_FALSE(av2_meta_class(kBollard));
  EXPECT_FALSE(av2_meta_class(30));
  EXPECT_FALSE(av2_meta_class(-2));
}

TEST(Bucketed, PairsWithoutClassesHaveNoScore) {
  Scene s = make_scene(kMixed);
  s.pair.labels.clear();
  EXPECT_FALSE(bucketed_sums(s.pair, s.predicted, s.scored));
}

TEST(Bucketed, EvaluatePairCarriesItAndTheSplitSumsIt) {
  const Scene s = make_scene(kMixed);
  infer::FlowPrediction p;
  p.flow = s.ego_flow;
  p.predicted.assign(kMixed.size(), 1);
  p.ground.assign(kMixed.size(), 0);
  const SceneResult scene = evaluate_pair(s.pair, p, EvalOptions{}, "a");
  ASSERT_TRUE(scene.bucketed);
  const EvalResult r = summarise({scene, scene});
  EXPECT_EQ(r.bucketed_scenes, 2);
  EXPECT_NEAR(r.bucketed.mean_dynamic(), 1.0, 1e-5);
  EXPECT_EQ(r.bucketed.points(MetaClass::kCar), 2 * (scene.bucketed->points(MetaClass::kCar)));
  EXPECT_TRUE(r.to_json().contains("bucketed"));
}

}  // namespace
}  // namespace sceneflow::eval
