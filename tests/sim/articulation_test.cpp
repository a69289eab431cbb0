// Articulated objects: a shape that swings about a joint of its moving object (a walking pedestrian's legs and
// arms). The ground truth of its points is checked against the closed-form planar motion composed with the
// swing, written out here.

#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "sceneflow/sim/ground_truth.hpp"
#include "sceneflow/sim/random.hpp"
#include "sceneflow/sim/world_config.hpp"
#include "sim/sim_fixtures.hpp"
#include "support/sim_reference.hpp"

namespace sceneflow::sim {
namespace {

using Eigen::Isometry3d;
using Eigen::Vector3d;

constexpr double kTwoPi = 6.28318530717958647692;

// A "walker" at (8, 3) heading 0.3 rad at 1.5 m/s: a torso box, and a leg box hanging from a hip joint at 0.9 m
// that swings about the walker's y axis by 0.4 sin(2π · 1.1 t + 0.5).
struct Walker {
  Vector3d hip = Vector3d(0, 0, 0.9);
  double amplitude = 0.4, frequency = 1.1, phase = 0.5;
  Isometry3d body(double t) const { return test::planar_pose(8.0, 3.0, 0.3, 1.5, 0.0, t); }
  Isometry3d leg(double t) const {
    const double angle = amplitude * std::sin(kTwoPi * frequency * t + phase);
    return body(t) * Eigen::Translation3d(hip) * Eigen::AngleAxisd(angle, Vector3d::UnitY()) *
           Eigen::Translation3d(-hip);
  }
};

World walker_world(const Walker& k) {
  World w = test::static_street();
  w.objects.resize(2);  // the side walls
  WorldObject o = test::box_object(7, 8.0, 3.0, 0.3, Vector3d(0.3, 0.4, 0.4), SemanticClass::kPedestrian);
  o.upright = true;
  o.shapes[0].pose.translation().z() = 1.3;  // torso: 0.9 to 1.7 m
  Isometry3d leg = Isometry3d::Identity();
  leg.translation() = Vector3d(0, 0, 0.45);
  o.shapes.push_back(Shape::box(Vector3d(0.12, 0.3, 0.45), leg));  // 0 to 0.9 m
  o.trajectory.speed = 1.5;
  o.swings.resize(2);  // the torso does not swing
  o.swings[1].pivot = k.hip;
  o.swings[1].axis = Vector3d::UnitY();
  o.swings[1].amplitude = k.amplitude;
  o.swings[1].frequency = k.frequency;
  o.swings[1].phase = k.phase;
  w.objects.push_back(o);
  return w;
}

TEST(Articulation, ASwingingLimbIsHitWhereItHangsAndMovesByItsOwnMotion) {
  const Walker k;
  World w = walker_world(k);
  w.ego.speed = 6.0;
  SensorConfig s = test::small_sensor();
  s.azimuth_step_deg = 0.25;
  s.beams = 48;
  const double t1 = 0.2, t2 = 0.3;
  const Sweep sweep1 = cast_sweep(w, s, t1, combine_seed(9, 0));
  const core::FramePair pair = simulate_pair(w, s, t1, t2 - t1, 9);
  const Isometry3d s1 = test::planar_pose(0, 0, 0, 6.0, 0, t1, s.mount_height_m);
  const Isometry3d s2 = test::planar_pose(0, 0, 0, 6.0, 0, t2, s.mount_height_m);
  int leg_points = 0, torso_points = 0;
  double leg_off_body = 0;  // how far the limb's flow is from its body's rigid motion
  for (Eigen::Index i = 0; i < pair.pos1.rows(); ++i) {
    const std::size_t j = static_cast<std::size_t>(i);
    if (pair.labels.at("object_id")[j] != 7) continue;
    const bool leg = sweep1.part[j] == 1;
    (leg ? leg_points : torso_points) += 1;
    const Isometry3d part1 = leg ? k.leg(t1) : k.body(t1), part2 = leg ? k.leg(t2) : k.body(t2);
    // The hit lies on the part's box as the part hangs at t1.
    const Vector3d local = part1.inverse() * sweep1.surface[j];
    const Vector3d half = leg ? Vector3d(0.12, 0.3, 0.45) : Vector3d(0.3, 0.4, 0.4);
    const Vector3d centre = leg ? Vector3d(0, 0, 0.45) : Vector3d(0, 0, 1.3);
    EXPECT_LT(((local - centre).cwiseAbs() - half).maxCoeff(), 1e-6) << "point " << i;
    const Vector3d p = pair.pos1.row(i).transpose().cast<double>();
    const Vector3d got = (pair.pos1.row(i) + pair.flow->row(i)).transpose().cast<double>();
    EXPECT_LT((got - s2.inverse() * part2 * part1.inverse() * s1 * p).norm(), 1e-4) << "point " << i;
    if (leg) {
      const Vector3d rigid = s2.inverse() * k.body(t2) * k.body(t1).inverse() * s1 * p;
      leg_off_body = std::max(leg_off_body, (got - rigid).norm());
    }
  }
  EXPECT_GT(leg_points, 20);
  EXPECT_GT(torso_points, 20);
  EXPECT_GT(leg_off_body, 0.05);  // the swing is not the body's motion
}

TEST(Articulation, AStillObjectDoesNotSwing) {
  const Walker k;
  World w = walker_world(k);
  w.objects.back().trajectory.speed = 0.0;
  EXPECT_FALSE(w.objects.back().articulated());
  EXPECT_TRUE(w.part_pose(w.objects.back(), 1, 0.37).isApprox(w.object_pose(w.objects.back(), 0.37)));
}

TEST(Articulation, GeneratedWorldsDifferOnlyInTheWalkersLimbs) {
  WorldConfig rigid;
  WorldConfig walking;
  walking.articulated_pedestrians = true;
  const World a = generate_world(rigid, 21), b = generate_world(walking, 21);
  ASSERT_EQ(a.objects.size(), b.objects.size());
  int walkers = 0;
  for (std::size_t i = 0; i < a.objects.size(); ++i) {
    const WorldObject &x = a.objects[i], &y = b.objects[i];
    EXPECT_EQ(x.trajectory.start, y.trajectory.start);
    EXPECT_EQ(x.trajectory.speed, y.trajectory.speed);
    EXPECT_TRUE(x.swings.empty());
    const bool walks = y.semantic == SemanticClass::kPedestrian && y.trajectory.moving();
    EXPECT_EQ(y.articulated(), walks) << "object " << i;
    if (!walks) continue;
    ++walkers;
    ASSERT_EQ(y.swings.size(), y.shapes.size());
    // Legs (shapes 0, 1) and arms (3, 4) swing, in opposite phase pairwise; torso (2) and head (5) do not.
    EXPECT_GT(y.swings[0].amplitude, 0);
    EXPECT_EQ(y.swings[2].amplitude, 0);
    EXPECT_EQ(y.swings[5].amplitude, 0);
    EXPECT_NEAR(std::remainder(y.swings[1].phase - y.swings[0].phase, kTwoPi), kTwoPi / 2, 1e-9);
    EXPECT_NEAR(std::remainder(y.swings[3].phase - y.swings[0].phase, kTwoPi), kTwoPi / 2, 1e-9);
    // One gait cycle per stride of 0.8 body heights: 1-2 m/s makes about one cycle a second.
    EXPECT_GT(y.swings[0].frequency, 0.5);
    EXPECT_LT(y.swings[0].frequency, 2.0);
  }
  EXPECT_GT(walkers, 0);
  EXPECT_TRUE(WorldConfig::from_json(nlohmann::json{{"articulated_pedestrians", true}}).articulated_pedestrians);
}

}  // namespace
}  // namespace sceneflow::sim
