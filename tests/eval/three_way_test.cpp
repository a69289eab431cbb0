#include "sceneflow/eval/three_way.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "sceneflow/eval/evaluate.hpp"
#include "sceneflow/sim/world.hpp"

namespace sceneflow::eval {
namespace {

constexpr std::int32_t kCar = static_cast<std::int32_t>(sim::SemanticClass::kCar);
constexpr std::int32_t kPedestrian = static_cast<std::int32_t>(sim::SemanticClass::kPedestrian);
constexpr std::int32_t kBuilding = static_cast<std::int32_t>(sim::SemanticClass::kBuilding);

struct Point {
  float x, y;
  std::int32_t semantic;
  float own_motion;  // m along +y on top of the ego flow
  float error;       // m of prediction error along +z
  bool scored = true;
};

// The sensor drives 1 m along +x, so every static point flows by (-1, 0, 0); `extra_static` background points
// with exact predictions are spread over a 20 m square.
struct Scene {
  core::FramePair pair;
  core::Points predicted;
  std::vector<std::uint8_t> scored;
};

Scene make_scene(const std::vector<Point>& points, int extra_static = 0) {
  Scene s;
  const auto n = static_cast<Eigen::Index>(points.size()) + extra_static;
  s.pair.pos1.resize(n, 3);
  core::Points flow(n, 3);
  s.predicted.resize(n, 3);
  auto& semantic = s.pair.labels["class"];
  for (Eigen::Index i = 0; i < n; ++i) {
    Point p{static_cast<float>(i % 7) * 3.f - 9.f, static_cast<float>(i % 5) * 4.f - 8.f, kBuilding, 0.f, 0.f};
    if (i < static_cast<Eigen::Index>(points.size())) p = points[static_cast<std::size_t>(i)];
    s.pair.pos1.row(i) << p.x, p.y, 0.3f * static_cast<float>(i % 3);
    flow.row(i) << -1.f, p.own_motion, 0.f;
    s.predicted.row(i) = flow.row(i) + Eigen::RowVector3f(0.f, 0.f, p.error);
    semantic.push_back(p.semantic);
    s.scored.push_back(p.scored ? 1 : 0);
  }
  s.pair.pos2 = s.pair.pos1 + flow;
  s.pair.flow = flow;
  Eigen::Matrix4d ego = Eigen::Matrix4d::Identity();
  ego(0, 3) = -1.0;
  s.pair.ego_motion = ego;
  s.pair.dt = 0.1;
  return s;
}

const std::vector<Point> kPoints = {
    {10.f, 0.f, kCar, 1.0f, 0.3f},          // foreground dynamic
    {12.f, 2.f, kCar, 0.f, 0.1f},           // foreground static (parked)
    {-5.f, 8.f, kBuilding, 0.f, 0.02f},     // background static
    {5.f, -8.f, kBuilding, 0.f, 0.04f},     // background static
    {40.f, 0.f, kPedestrian, 0.f, 0.5f},    // foreground static, beyond the close range
    {60.f, 0.f, kBuilding, 0.f, 9.f},       // beyond the range: not scored
    {0.f, -20.f, kBuilding, 0.2f, 0.7f},    // background dynamic: counted, not in the mean
    {3.f, 3.f, kCar, 1.0f, 5.f, false},     // not scored (e.g. ground)
};

TEST(ThreeWay, SplitsPointsIntoTheChallengeCategoriesAndAveragesThree) {
  const Scene s = make_scene(kPoints);
  const auto r = three_way_sums(s.pair, s.predicted, s.scored);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->full.foreground_dynamic.count, 1);
  EXPECT_EQ(r->full.foreground_static.count, 2);
  EXPECT_EQ(r->full.background_static.count, 2);
  EXPECT_EQ(r->full.background_dynamic.count, 1);
  EXPECT_NEAR(r->full.foreground_dynamic.epe(), 0.3, 1e-6);
  EXPECT_NEAR(r->full.foreground_static.epe(), 0.3, 1e-6);
  EXPECT_NEAR(r->full.background_static.epe(), 0.03, 1e-6);
  EXPECT_NEAR(r->full.background_dynamic.epe(), 0.7, 1e-6);
  EXPECT_NEAR(r->full.epe(), (0.3 + 0.3 + 0.03) / 3, 1e-6);
  // Within 35 m the pedestrian at x = 40 drops out.
  EXPECT_EQ(r->close.foreground_static.count, 1);
  EXPECT_NEAR(r->close.epe(), (0.3 + 0.1 + 0.03) / 3, 1e-6);
}

TEST(ThreeWay, TheDynamicThresholdIsASpeedScaledByTheTimeStep) {
  Scene s = make_scene(kPoints);
  s.pair.dt = 0.5;  // 0.5 m/s over 0.5 s: 0.25 m, so the building moving 0.2 m counts as static
  const auto r = three_way_sums(s.pair, s.predicted, s.scored);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->full.background_dynamic.count, 0);
  EXPECT_EQ(r->full.background_static.count, 3);
  EXPECT_NEAR(r->full.background_static.epe(), (0.02 + 0.04 + 0.7) / 3, 1e-6);
  EXPECT_EQ(r->full.foreground_dynamic.count, 1);  // 1 m is still above 0.25 m
}

TEST(ThreeWay, WithoutPosesTheEgoMotionComesFromTheFlow) {
  Scene s = make_scene(kPoints, 60);
  const auto with_poses = three_way_sums(s.pair, s.predicted, s.scored);
  s.pair.ego_motion.reset();
  s.pair.dt.reset();  // 0.1 s by default
  const auto fitted = three_way_sums(s.pair, s.predicted, s.scored);
  ASSERT_TRUE(with_poses && fitted);
  EXPECT_EQ(fitted->full.foreground_dynamic.count, with_poses->full.foreground_dynamic.count);
  EXPECT_EQ(fitted->full.background_dynamic.count, with_poses->full.background_dynamic.count);
  EXPECT_EQ(fitted->full.background_static.count, with_poses->full.background_static.count);
  EXPECT_NEAR(fitted->full.epe(), with_poses->full.epe(), 1e-6);
}

TEST(ThreeWay, AForegroundLabelWinsOverTheClassAndNoLabelsMeansNoSplit) {
  Scene s = make_scene(kPoints);
  s.pair.labels["foreground"].assign(kPoints.size(), 0);  // nothing is foreground
  auto r = three_way_sums(s.pair, s.predicted, s.scored);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->full.foreground_dynamic.count + r->full.foreground_static.count, 0);
  EXPECT_NEAR(r->full.epe(), r->full.background_static.epe(), 1e-9);  // the empty categories are left out
  s.pair.labels.clear();
  EXPECT_FALSE(three_way_sums(s.pair, s.predicted, s.scored));
  EXPECT_TRUE(std::isnan(ThreeWaySums{}.epe()));
}

TEST(ThreeWay, EvaluationSumsThePointsOfEveryScene) {
  const Scene a = make_scene(kPoints);
  std::vector<Point> other = kPoints;
  other[0].error = 0.9f;  // a second scene whose dynamic car is worse
  const Scene b = make_scene(other);
  std::vector<SceneResult> scenes;
  for (const Scene* s : {&a, &b}) {
    infer::FlowPrediction p;
    p.flow = s->predicted;
    p.predicted.assign(s->scored.size(), 1);
    p.ground.resize(s->scored.size());
    for (std::size_t i = 0; i < s->scored.size(); ++i) p.ground[i] = s->scored[i] ? 0 : 1;
    scenes.push_back(evaluate_pair(s->pair, p, {}, "scene"));
  }
  const EvalResult r = summarise(std::move(scenes));
  EXPECT_EQ(r.three_way_scenes, 2);
  EXPECT_EQ(r.three_way.full.foreground_dynamic.count, 2);
  EXPECT_NEAR(r.three_way.full.foreground_dynamic.epe(), 0.6, 1e-6);
  EXPECT_NEAR(r.three_way.full.epe(), (0.6 + 0.3 + 0.03) / 3, 1e-6);
  const nlohmann::json j = r.to_json(false);
  EXPECT_NEAR(j.at("three_way").at("full").at("epe_3way").get<double>(), (0.6 + 0.3 + 0.03) / 3, 1e-6);
  EXPECT_EQ(j.at("three_way").at("full").at("background_dynamic").at("points").get<int>(), 2);
}

}  // namespace
}  // namespace sceneflow::eval
