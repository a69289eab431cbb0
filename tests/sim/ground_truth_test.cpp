#include "sceneflow/sim/ground_truth.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>

#include "sceneflow/core/error.hpp"
#include "sim/sim_fixtures.hpp"
#include "support/sim_reference.hpp"

namespace sceneflow::sim {
namespace {

using Eigen::Isometry3d;
using Eigen::Vector3d;

// Ego: start (0, -1), heading 0.05 rad, 10 m/s, turning at 0.2 rad/s.
constexpr test::EgoPath kEgo;

World moving_ego(World w) { return kEgo.on(std::move(w)); }
Isometry3d expected_sensor(double t, double h) { return kEgo.sensor(t, h); }

TEST(GroundTruth, StaticSceneFlowIsExactlyTheInverseEgoMotion) {
  const World w = moving_ego(test::static_street());
  SensorConfig s = test::small_sensor();
  s.range_noise_m = 0.03;  // the rigid map applies to the measured point, noise or not
  const double t1 = 0.3, dt = 0.1;
  const core::FramePair pair = simulate_pair(w, s, t1, dt, 5);
  ASSERT_GT(pair.pos1.rows(), 1000);
  ASSERT_TRUE(pair.flow);
  // pos1 + gt = S(t2)^-1 S(t1) pos1, with S from closed-form planar motion.
  const Isometry3d m = expected_sensor(t1 + dt, s.mount_height_m).inverse() * expected_sensor(t1, s.mount_height_m);
  double worst = 0;
  for (Eigen::Index i = 0; i < pair.pos1.rows(); ++i) {
    const Vector3d p = pair.pos1.row(i).transpose().cast<double>();
    const Vector3d got = (pair.pos1.row(i) + pair.flow->row(i)).transpose().cast<double>();
    worst = std::max(worst, (got - m * p).norm());
  }
  EXPECT_LT(worst, 1e-4);
  for (std::int32_t v : pair.labels.at("moving")) EXPECT_EQ(v, 0);
}

TEST(GroundTruth, MovingBoxFlowIsItsMotionComposedWithEgoMotion) {
  World w = moving_ego(test::static_street());
  w.objects.resize(2);  // keep the side walls only
  WorldObject box = test::box_object(9, 14.0, 4.0, 1.2, Vector3d(2.0, 0.9, 0.8), SemanticClass::kCar);
  box.trajectory.speed = 8.0;
  box.trajectory.yaw_rate = -0.6;
  w.objects.push_back(box);
  const SensorConfig s = test::small_sensor();
  const double t1 = 0.0, t2 = 0.1;
  const core::FramePair pair = simulate_pair(w, s, t1, t2 - t1, 6);
  const Isometry3d s1 = expected_sensor(t1, s.mount_height_m), s2 = expected_sensor(t2, s.mount_height_m);
  const Isometry3d b1 = test::planar_pose(14.0, 4.0, 1.2, 8.0, -0.6, t1);
  const Isometry3d b2 = test::planar_pose(14.0, 4.0, 1.2, 8.0, -0.6, t2);
  const Isometry3d on_box = s2.inverse() * b2 * b1.inverse() * s1;
  const Isometry3d static_map = s2.inverse() * s1;
  int box_points = 0;
  for (Eigen::Index i = 0; i < pair.pos1.rows(); ++i) {
    const Vector3d p = pair.pos1.row(i).transpose().cast<double>();
    const Vector3d got = (pair.pos1.row(i) + pair.flow->row(i)).transpose().cast<double>();
    const bool on = pair.labels.at("object_id")[static_cast<std::size_t>(i)] == 9;
    box_points += on ? 1 : 0;
    EXPECT_LT((got - (on ? on_box : static_map) * p).norm(), 1e-4) << "point " << i;
    EXPECT_EQ(pair.labels.at("moving")[static_cast<std::size_t>(i)], on ? 1 : 0);
  }
  EXPECT_GT(box_points, 30);
}

// Index of the ray (ring, column) of a sweep.
std::map<std::pair<int, int>, std::int64_t> grid_index(const Sweep& s) {
  std::map<std::pair<int, int>, std::int64_t> m;
  for (std::int64_t i = 0; i < s.size(); ++i) m[{s.ring[static_cast<std::size_t>(i)], s.column[static_cast<std::size_t>(i)]}] = i;
  return m;
}

TEST(GroundTruth, VisiblePointsLandOnSurfacesHitBySweepTwo) {
  World w = moving_ego(test::static_street());
  WorldObject box = test::box_object(9, 9.0, -4.0, 0.0, Vector3d(2.2, 0.9, 0.8), SemanticClass::kCar);
  box.trajectory.speed = 12.0;
  box.trajectory.yaw_rate = 0.3;
  w.objects.push_back(box);
  SensorConfig s = test::small_sensor();
  s.beams = 24;
  s.azimuth_step_deg = 0.4;
  const double t1 = 0.0, t2 = 0.1;
  const RayCaster snap2 = w.snapshot(t2);
  const Sweep a = cast_sweep(w, s, t1, 1);
  const Sweep b = cast_sweep(w, snap2, s, w.sensor_pose(t2, s.mount_height_m), t2, 2);
  const core::FramePair pair = make_frame_pair(w, s, a, b, snap2);
  const auto grid = grid_index(b);
  int checked = 0, close = 0, box_checked = 0;
  for (Eigen::Index i = 0; i < pair.pos1.rows(); i += 7) {
    if (pair.labels.at("occluded")[static_cast<std::size_t>(i)]) continue;
    const Eigen::Vector3f q = pair.pos1.row(i) + pair.flow->row(i);
    // Nearest sweep-2 point and the spacing of sweep 2's scan grid around it.
    std::int64_t best = 0;
    double best_d = 1e9;
    for (Eigen::Index j = 0; j < pair.pos2.rows(); ++j) {
      const double d = (pair.pos2.row(j).transpose() - q).norm();
      if (d < best_d) {
        best_d = d;
        best = j;
      }
    }
    const int ring = b.ring[static_cast<std::size_t>(best)], col = b.column[static_cast<std::size_t>(best)];
    double spacing = 0;
    for (auto [dr, dc] : {std::pair{1, 0}, {-1, 0}, {0, 1}, {0, -1}}) {
      auto it = grid.find({ring + dr, (col + dc + s.columns()) % s.columns()});
      if (it != grid.end()) spacing = std::max(spacing, static_cast<double>((pair.pos2.row(it->second) - pair.pos2.row(best)).norm()));
    }
    ++checked;
    box_checked += pair.labels.at("object_id")[static_cast<std::size_t>(i)] == 9 ? 1 : 0;
    if (best_d <= spacing + 1e-3) ++close;
  }
  ASSERT_GT(checked, 500);
  EXPECT_GT(box_checked, 5);
  EXPECT_GE(close, checked * 995 / 1000) << close << " of " << checked;
}

TEST(GroundTruth, VisiblePointsLieExactlyOnTheirSurfaceAtTimeTwo) {
  World w = moving_ego(test::static_street());
  WorldObject box = test::box_object(9, 9.0, -4.0, 0.0, Vector3d(2.2, 0.9, 0.8), SemanticClass::kCar);
  box.trajectory.speed = 12.0;
  w.objects.push_back(box);
  const SensorConfig s = test::small_sensor();
  const double t2 = 0.1;
  const core::FramePair pair = simulate_pair(w, s, 0.0, t2, 3);
  const Isometry3d s2 = expected_sensor(t2, s.mount_height_m);
  const Isometry3d b2 = test::planar_pose(9.0, -4.0, 0.0, 12.0, 0.0, t2);
  int box_points = 0;
  for (Eigen::Index i = 0; i < pair.pos1.rows(); ++i) {
    const Vector3d q = s2 * (pair.pos1.row(i) + pair.flow->row(i)).transpose().cast<double>();
    const std::int32_t id = pair.labels.at("object_id")[static_cast<std::size_t>(i)];
    if (id == 0) {
      EXPECT_NEAR(q.z(), 0.0, 1e-4);  // the flat ground
    } else if (id == 1 || id == 2) {
      EXPECT_NEAR(std::abs(q.y()), 11.0, 1e-4);  // inner faces of the side walls
    } else if (id == 9) {
      // On one face of the box at t2, in its frame (footprint centre, z up).
      const Vector3d l = b2.inverse() * q - Vector3d(0, 0, 0.8);
      const double on_face = std::min({std::abs(std::abs(l.x()) - 2.2), std::abs(std::abs(l.y()) - 0.9),
                                       std::abs(std::abs(l.z()) - 0.8)});
      EXPECT_LT(on_face, 1e-4);
      ++box_points;
    }
  }
  EXPECT_GT(box_points, 20);
}

TEST(GroundTruth, PointsHiddenAtTimeTwoAreFlaggedOccluded) {
  // A wall 20 m ahead and a box crossing in front of it between the sweeps.
  World w;
  w.ground = test::flat_ground();
  w.objects.push_back(test::box_object(1, 21.0, 0.0, 0.0, Vector3d(1, 15, 5)));
  WorldObject box = test::box_object(2, 10.0, -4.0, M_PI / 2, Vector3d(1.0, 1.0, 2.5), SemanticClass::kCar);
  box.trajectory.speed = 40.0;  // reaches y = 0 at t = 0.1
  w.objects.push_back(box);
  SensorConfig s = test::small_sensor();
  s.azimuth_step_deg = 0.5;
  const core::FramePair pair = simulate_pair(w, s, 0.0, 0.1, 4);
  const Isometry3d s2 = test::planar_pose(0, 0, 0, 0, 0, 0.1, s.mount_height_m);
  const Isometry3d b2 = test::planar_pose(10.0, -4.0, M_PI / 2, 40.0, 0.0, 0.1);
  Eigen::Isometry3d local = Eigen::Isometry3d::Identity();
  local.translation() = Vector3d(0, 0, 2.5);
  const Shape box_shape = Shape::box(Vector3d(1.0, 1.0, 2.5), local);
  int hidden = 0;
  for (Eigen::Index i = 0; i < pair.pos1.rows(); ++i) {
    if (pair.labels.at("object_id")[static_cast<std::size_t>(i)] != 1) continue;
    const Vector3d q = s2 * (pair.pos1.row(i) + pair.flow->row(i)).transpose().cast<double>();
    const Vector3d o = s2.translation();
    const double r = (q - o).norm();
    // Brute force: does the segment from the sensor to q pass through the box at t2?
    const Isometry3d inv = (b2 * box_shape.pose).inverse();
    const bool blocked = intersect_local(box_shape, inv * o, inv.linear() * ((q - o) / r), 0, r - 0.05).has_value();
    hidden += blocked ? 1 : 0;
    EXPECT_EQ(pair.labels.at("occluded")[static_cast<std::size_t>(i)], blocked ? 1 : 0) << "wall point " << i;
  }
  EXPECT_GT(hidden, 20);
}

TEST(GroundTruth, PointsLeavingTheRangeAreFlaggedOccluded) {
  World w;
  w.ground = test::flat_ground();
  w.objects.push_back(test::box_object(1, 20.0, 0.0, 0.0, Vector3d(1, 30, 8)));
  w.ego.yaw = M_PI;  // driving away from the wall
  w.ego.speed = 20.0;
  SensorConfig s = test::small_sensor();
  s.max_range_m = 25.0;
  const core::FramePair pair = simulate_pair(w, s, 0.0, 0.1, 4);
  int out_of_range = 0;
  for (Eigen::Index i = 0; i < pair.pos1.rows(); ++i) {
    const double r2 = (pair.pos1.row(i) + pair.flow->row(i)).norm();
    if (r2 > 25.0 + 0.01) {
      ++out_of_range;
      EXPECT_EQ(pair.labels.at("occluded")[static_cast<std::size_t>(i)], 1);
    }
  }
  EXPECT_GT(out_of_range, 20);
}

TEST(GroundTruth, GroundLabelIsExactlyTheGroundSurface) {
  const World w = moving_ego(test::static_street());
  const SensorConfig s = test::small_sensor();
  const core::FramePair pair = simulate_pair(w, s, 0.0, 0.1, 1);
  const Isometry3d s1 = expected_sensor(0.0, s.mount_height_m);
  int ground = 0;
  for (Eigen::Index i = 0; i < pair.pos1.rows(); ++i) {
    const Vector3d p = s1 * pair.pos1.row(i).transpose().cast<double>();
    const bool on_ground = std::abs(p.z()) < 1e-4;
    EXPECT_EQ(pair.labels.at("ground")[static_cast<std::size_t>(i)], on_ground ? 1 : 0) << "point " << i;
    ground += on_ground ? 1 : 0;
  }
  EXPECT_GT(ground, 500);
  ASSERT_EQ(pair.labels2.at("ground").size(), static_cast<std::size_t>(pair.pos2.rows()));
}

TEST(GroundTruth, SimulatePairIsDeterministicPerSeed) {
  World w = moving_ego(test::static_street());
  SensorConfig s = test::small_sensor();
  s.range_noise_m = 0.02;
  s.dropout = 0.05;
  const core::FramePair a = simulate_pair(w, s, 0.0, 0.1, 8), b = simulate_pair(w, s, 0.0, 0.1, 8);
  const core::FramePair c = simulate_pair(w, s, 0.0, 0.1, 9);
  EXPECT_EQ(a.pos1, b.pos1);
  EXPECT_EQ(a.pos2, b.pos2);
  EXPECT_EQ(*a.flow, *b.flow);
  EXPECT_EQ(a.labels, b.labels);
  EXPECT_TRUE(a.pos1.rows() != c.pos1.rows() || a.pos1 != c.pos1);
}

TEST(GroundTruth, NonPositiveDtIsAConfigErrorNamingDt) {
  const World w = test::static_street();
  for (double dt : {0.0, -0.1}) {
    try {
      simulate_pair(w, test::small_sensor(), 0.0, dt, 1);
      FAIL() << "expected core::ConfigError";
    } catch (const core::ConfigError& e) {
      EXPECT_EQ(e.key(), "dt");
      EXPECT_NE(std::string(e.what()).find("must be > 0"), std::string::npos);
    }
  }
}

}  // namespace
}  // namespace sceneflow::sim
