#include "sceneflow/registration/clusters.hpp"

#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <numeric>
#include <optional>
#include <random>

#include "sceneflow/core/error.hpp"
#include "sceneflow/registration/point_index.hpp"
#include "support/rigid_motions.hpp"

namespace sceneflow::registration {
namespace {

core::Points random_cloud(std::int64_t n, float extent, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(0.f, extent);
  core::Points p(n, 3);
  for (std::int64_t i = 0; i < n; ++i) p.row(i) << u(rng), u(rng), u(rng);
  return p;
}

TEST(PointIndex, NearestAndWithinMatchBruteForce) {
  const core::Points cloud = random_cloud(500, 5.f, 3), queries = random_cloud(50, 5.f, 4);
  const PointIndex index(cloud);
  std::vector<std::int64_t> found;
  for (Eigen::Index q = 0; q < queries.rows(); ++q) {
    const float query[3] = {queries(q, 0), queries(q, 1), queries(q, 2)};
    const Eigen::VectorXf d2 = (cloud.rowwise() - queries.row(q)).rowwise().squaredNorm();
    Eigen::Index best = 0;
    d2.minCoeff(&best);
    const PointIndex::Neighbour n = index.nearest(query);
    EXPECT_EQ(n.index, best);
    EXPECT_NEAR(n.dist2, d2(best), 1e-5f);
    index.within(query, 0.8f, found);
    std::sort(found.begin(), found.end());
    std::vector<std::int64_t> expected;
    for (Eigen::Index i = 0; i < cloud.rows(); ++i) {
      if (d2(i) <= 0.64f) expected.push_back(i);
    }
    EXPECT_EQ(found, expected);
  }
  const float origin[3] = {0.f, 0.f, 0.f};
  EXPECT_EQ(PointIndex(core::Points(0, 3)).nearest(origin).index, -1);
}

TEST(PointIndex, ABoundedSearchFindsTheNearestPointOnlyWithinTheBound) {
  const core::Points cloud = random_cloud(2000, 6.f, 7), queries = random_cloud(300, 7.f, 8);
  const PointIndex index(cloud);
  std::int64_t found = 0, beyond = 0;
  for (Eigen::Index q = 0; q < queries.rows(); ++q) {
    const float query[3] = {queries(q, 0), queries(q, 1), queries(q, 2)};
    const PointIndex::Neighbour nearest = index.nearest(query);
    for (const double bound : {0.01, 0.04, 0.1, 1.0}) {
      const PointIndex::Neighbour within = index.nearest(query, bound);
      if (static_cast<double>(nearest.dist2) <= bound) {
        ++found;
        EXPECT_EQ(within.index, nearest.index) << "query " << q << ", bound " << bound;
        EXPECT_EQ(within.dist2, nearest.dist2);
      } else {
        ++beyond;
        EXPECT_EQ(within.index, -1) << "query " << q << ", bound " << bound;
      }
    }
    // The bound is inclusive, to the last bit of the squared distance.
    const double exact = nearest.dist2;
    EXPECT_EQ(index.nearest(query, exact).index, nearest.index);
    EXPECT_EQ(index.nearest(query, std::nextafter(exact, 0.0)).index, -1);
  }
  EXPECT_GT(found, 100);
  EXPECT_GT(beyond, 100);
  const float origin[3] = {0.f, 0.f, 0.f};
  EXPECT_EQ(PointIndex(core::Points(0, 3)).nearest(origin, 1.0).index, -1);
  EXPECT_EQ(index.nearest(origin, -1.0).index, -1);
}

TEST(PointIndex, AMovedIndexStillAnswers) {
  const core::Points cloud = random_cloud(300, 5.f, 5);
  std::optional<PointIndex> held;
  {
    PointIndex built(cloud);
    held.emplace(std::move(built));
  }  // the index it was moved from is gone
  PointIndex assigned(core::Points(0, 3));
  assigned = std::move(*held);
  held.reset();
  for (Eigen::Index i = 0; i < cloud.rows(); i += 37) {
    const float query[3] = {cloud(i, 0), cloud(i, 1), cloud(i, 2)};
    EXPECT_EQ(assigned.nearest(query).index, i);
    EXPECT_EQ(assigned.nearest(query).dist2, 0.f);
  }
}

TEST(PointIndex, SurfaceNormalsOfAPlaneAndNoneOnALine) {
  core::Points plane = random_cloud(400, 4.f, 5);
  plane.col(2) = (0.5f * plane.col(0)).array() + 1.f;  // z = x/2 + 1: normal ±(−1, 0, 2)/√5
  const PointIndex on_plane(plane);
  std::vector<std::int64_t> scratch;
  Eigen::Vector3d normal;
  for (std::int64_t i = 0; i < 400; i += 37) {
    ASSERT_TRUE(fit_surface_normal(on_plane, i, 12, scratch, normal));
    EXPECT_NEAR(std::abs(normal.dot(Eigen::Vector3d(-1, 0, 2).normalized())), 1.0, 1e-4);
  }
  core::Points line(100, 3);
  for (Eigen::Index i = 0; i < 100; ++i) line.row(i) << 0.05f * static_cast<float>(i), 1.f, 2.f;
  EXPECT_FALSE(fit_surface_normal(PointIndex(line), 50, 12, scratch, normal));
}

// Reference: union-find over every pair within the radius, labelled by the documented rule.
std::vector<std::int32_t> brute_force_clusters(const core::Points& p, double radius, std::int64_t min_points) {
  const auto n = static_cast<std::size_t>(p.rows());
  std::vector<std::size_t> parent(n);
  std::iota(parent.begin(), parent.end(), 0);
  const auto find = [&](std::size_t i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  };
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 1; j < n; ++j) {
      if ((p.row(static_cast<Eigen::Index>(i)) - p.row(static_cast<Eigen::Index>(j))).squaredNorm() <= radius * radius) {
        parent[find(i)] = find(j);
      }
    }
  }
  std::map<std::size_t, std::vector<std::size_t>> components;
  for (std::size_t i = 0; i < n; ++i) components[find(i)].push_back(i);
  std::vector<std::vector<std::size_t>> sorted;
  for (auto& [root, members] : components) sorted.push_back(members);
  std::sort(sorted.begin(), sorted.end(), [](const auto& a, const auto& b) {
    return a.size() != b.size() ? a.size() > b.size() : a.front() < b.front();
  });
  std::vector<std::int32_t> labels(n, -1);
  for (std::size_t c = 0; c < sorted.size(); ++c) {
    if (static_cast<std::int64_t>(sorted[c].size()) < min_points) break;
    for (std::size_t i : sorted[c]) labels[i] = static_cast<std::int32_t>(c);
  }
  return labels;
}

TEST(EuclideanClusters, MatchUnionFindOverAllPairs) {
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    const core::Points cloud = random_cloud(600, 10.f, seed);
    for (double radius : {0.6, 1.0}) {
      EXPECT_EQ(euclidean_clusters(cloud, radius, 4), brute_force_clusters(cloud, radius, 4))
          << "seed " << seed << " radius " << radius;
    }
  }
  EXPECT_TRUE(euclidean_clusters(core::Points(0, 3), 0.5, 1).empty());
}

TEST(EuclideanClusters, MatchUnionFindOnDenseSurfacesWithNarrowGaps) {
  // Hundreds of points per linking radius (a close wall of a dense sweep), walls split by gaps just below and
  // just above the radius, and scattered points between them.
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  core::Points cloud(2400, 3);
  for (Eigen::Index i = 0; i < cloud.rows(); ++i) {
    const int wall = static_cast<int>(i % 4);
    const float x0 = std::array<float, 4>{0.f, 3.1f, 6.0f + 0.9f, 0.f}[static_cast<std::size_t>(wall)];
    if (wall == 3) {
      cloud.row(i) << 10.f * u(rng), 3.f * u(rng), 3.f * u(rng);
    } else {
      cloud.row(i) << x0 + 3.f * u(rng), 0.5f * u(rng), 2.f * u(rng);
    }
  }
  for (double radius : {0.25, 0.5, 1.25}) {
    EXPECT_EQ(euclidean_clusters(cloud, radius, 3), brute_force_clusters(cloud, radius, 3)) << "radius " << radius;
  }
}

// Points on the faces of an axis-aligned box [lo, hi] normal to the first `axes` axes (2: the vertical faces, what
// a LiDAR sees of a car), drawn by the sampling seed.
core::Points box_surface(const Eigen::Vector3f& lo, const Eigen::Vector3f& hi, std::int64_t n, std::uint64_t seed,
                         int axes = 3) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  core::Points p(n, 3);
  for (std::int64_t i = 0; i < n; ++i) {
    Eigen::Vector3f x = lo + (hi - lo).cwiseProduct(Eigen::Vector3f(u(rng), u(rng), u(rng)));
    const int axis = static_cast<int>(i % axes);
    x(axis) = (i / 3) % 2 ? hi(axis) : lo(axis);
    p.row(i) = x.transpose();
  }
  return p;
}

TEST(ClusterRefinement, RecoversAMovingObjectAndSilencesNoiseOnStaticStructure) {
  // Frame 1: a static wall and a car-sized box 4 m away; frame 2: both sampled afresh, the box moved.
  const Eigen::Vector3f wall_lo(-6.f, 5.f, 0.f), wall_hi(6.f, 5.4f, 2.5f);
  const Eigen::Vector3f car_lo(-2.f, -1.f, 0.2f), car_hi(2.f, 1.f, 1.6f);
  const RigidMotion car_motion = test::yaw_motion(0.03f, Eigen::Vector3f(0.6f, 0.5f, 0.f));
  const core::Points wall1 = box_surface(wall_lo, wall_hi, 3000, 1), car1 = box_surface(car_lo, car_hi, 1500, 2, 2);
  const core::Points wall2 = box_surface(wall_lo, wall_hi, 3000, 3);
  const core::Points car2 = car_motion.apply(box_surface(car_lo, car_hi, 1500, 4, 2));
  core::Points pos1(4500, 3), pos2(4500, 3);
  pos1 << wall1, car1;
  pos2 << wall2, car2;
  // The estimate: zero flow plus 5 cm of noise on every point.
  std::mt19937_64 rng(9);
  std::normal_distribution<float> noise(0.f, 0.05f);
  core::Points flow(4500, 3);
  for (Eigen::Index i = 0; i < flow.rows(); ++i) flow.row(i) << noise(rng), noise(rng), noise(rng);

  ClusterRefinementStats stats;
  const core::Points refined = refine_flow_by_clusters(pos1, flow, pos2, {}, &stats);
  EXPECT_EQ(stats.clusters, 2);
  EXPECT_EQ(stats.points_refined, 4500);
  const core::Points truth_car = car_motion.apply(car1) - car1;
  const double car_error = (refined.bottomRows(1500) - truth_car).rowwise().norm().mean();
  const double wall_error = refined.topRows(3000).rowwise().norm().mean();
  const double noisy_error = flow.topRows(3000).rowwise().norm().mean();
  EXPECT_LT(car_error, 0.03);   // zero flow's error there is about 0.8 m
  EXPECT_LT(wall_error, 0.01);  // the noise alone is about 0.08 m
  EXPECT_GT(noisy_error, 0.07);
  EXPECT_GE(stats.icp_chosen, 1);

  // Told the ego motion the estimate was made under (here none: the identity), static structure keeps it
  // exactly, while the moving object still gets its own motion.
  const RigidMotion ego;
  const core::Points with_ego = refine_flow_by_clusters(pos1, flow, pos2, {}, &stats, &ego);
  EXPECT_EQ(stats.ego_kept, 1);
  EXPECT_LT(with_ego.topRows(3000).cwiseAbs().maxCoeff(), 1e-6f);
  EXPECT_LT((with_ego.bottomRows(1500) - truth_car).rowwise().norm().mean(), 0.03);
}

TEST(ClusterRefinement, KeepsTheEgoMotionWhereTheSurfacesDoNotPinTheSearchedMotionDown) {
  // A static flat panel seen edge-on to the sensor's travel (the side of a parked car): frame 2 sees it 0.5 m
  // further along, as a crop that moves with the sensor does, so sliding it 0.5 m along itself fits frame 2
  // better than the ego motion. A box moving along x, whose x faces pin that motion down. A line of points (a
  // scan ring, no surface normals) moving across itself.
  const auto panel = [](float x0, std::uint64_t seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<float> u(0.f, 1.f);
    core::Points p(2000, 3);
    for (Eigen::Index i = 0; i < p.rows(); ++i) p.row(i) << x0 + 4.f * u(rng), 3.f, 1.5f * u(rng);
    return p;
  };
  const core::Points panel1 = panel(0.f, 1), panel2 = panel(0.5f, 2);
  const Eigen::Vector3f car_lo(-2.f, -6.f, 0.2f), car_hi(2.f, -4.f, 1.6f);
  const Eigen::Vector3f car_shift(0.6f, 0.f, 0.f);
  const core::Points car1 = box_surface(car_lo, car_hi, 1500, 3, 2);
  const core::Points car2 = box_surface(car_lo + car_shift, car_hi + car_shift, 1500, 4, 2);
  core::Points ring1(200, 3);
  for (Eigen::Index i = 0; i < 200; ++i) ring1.row(i) << -10.f, -12.f + 0.02f * static_cast<float>(i), 1.f;
  const core::Points ring2 = ring1.rowwise() + Eigen::RowVector3f(0.4f, 0.f, 0.f);
  core::Points pos1(3700, 3), pos2(3700, 3), flow(3700, 3);
  pos1 << panel1, car1, ring1;
  pos2 << panel2, car2, ring2;
  // The estimate slides the panel, and has the box's and the ring's motion.
  flow.topRows(2000).rowwise() = Eigen::RowVector3f(0.5f, 0.f, 0.f);
  flow.middleRows(2000, 1500).rowwise() = car_shift.transpose();
  flow.bottomRows(200).rowwise() = Eigen::RowVector3f(0.4f, 0.f, 0.f);
  const RigidMotion ego;
  ClusterRefinementOptions options;
  options.search_radius = 0;  // the estimate's own motions only

  ClusterRefinementStats stats;
  const core::Points slid = refine_flow_by_clusters(pos1, flow, pos2, options, &stats, &ego);
  ASSERT_EQ(stats.clusters, 3);
  EXPECT_EQ(stats.unconstrained, 0);
  EXPECT_GT(slid.topRows(2000).col(0).mean(), 0.3f);  // without the test the panel slides

  options.min_constraint = 0.05;
  const core::Points refined = refine_flow_by_clusters(pos1, flow, pos2, options, &stats, &ego);
  EXPECT_EQ(stats.unconstrained, 1);
  EXPECT_EQ(stats.ego_kept, 1);
  EXPECT_LT(refined.topRows(2000).cwiseAbs().maxCoeff(), 1e-6f);
  // The box keeps its own motion (the ego motion is 0.6 m away from it).
  EXPECT_LT((refined.middleRows(2000, 1500).rowwise() - car_shift.transpose()).rowwise().norm().mean(), 0.05);
  EXPECT_LT((refined.bottomRows(200).rowwise() - Eigen::RowVector3f(0.4f, 0.f, 0.f)).rowwise().norm().maxCoeff(),
            0.02);  // no normals: nothing known against its motion

  // Without an ego motion there is nothing to fall back to: the test is not applied.
  refine_flow_by_clusters(pos1, flow, pos2, options, &stats);
  EXPECT_EQ(stats.unconstrained, 0);
}

TEST(ClusterRefinement, LeavesClustersTheEstimateCallsStillOrTooWideToMoveWithTheEgoMotion) {
  // A wall and a moving box as above; the estimate has the wall still (1 cm of noise) and half the box's
  // motion. With min_estimated_motion the wall keeps the ego motion without a search, the box is refined.
  const Eigen::Vector3f wall_lo(-6.f, 5.f, 0.f), wall_hi(6.f, 5.4f, 2.5f);
  const Eigen::Vector3f car_lo(-2.f, -1.f, 0.2f), car_hi(2.f, 1.f, 1.6f);
  const RigidMotion car_motion = test::yaw_motion(0.03f, Eigen::Vector3f(0.6f, 0.5f, 0.f));
  const core::Points wall1 = box_surface(wall_lo, wall_hi, 3000, 1), car1 = box_surface(car_lo, car_hi, 1500, 2, 2);
  core::Points pos1(4500, 3), pos2(4500, 3);
  pos1 << wall1, car1;
  pos2 << box_surface(wall_lo, wall_hi, 3000, 3), car_motion.apply(box_surface(car_lo, car_hi, 1500, 4, 2));
  const core::Points truth_car = car_motion.apply(car1) - car1;
  std::mt19937_64 rng(5);
  std::normal_distribution<float> noise(0.f, 0.01f);
  core::Points flow(4500, 3);
  for (Eigen::Index i = 0; i < 3000; ++i) flow.row(i) << noise(rng), noise(rng), noise(rng);
  flow.bottomRows(1500) = 0.5f * truth_car;
  const RigidMotion ego;

  ClusterRefinementOptions options;
  options.min_estimated_motion = 0.1;  // the wall's estimate departs by about 0.016 m, the box's by about 0.4 m
  ClusterRefinementStats stats;
  const core::Points refined = refine_flow_by_clusters(pos1, flow, pos2, options, &stats, &ego);
  EXPECT_EQ(stats.clusters, 2);
  EXPECT_EQ(stats.still_by_estimate, 1);
  EXPECT_EQ(stats.ego_kept, 1);
  EXPECT_LT(refined.topRows(3000).cwiseAbs().maxCoeff(), 1e-6f);
  EXPECT_LT((refined.bottomRows(1500) - truth_car).rowwise().norm().mean(), 0.03);

  // Above the box's estimated motion, nothing is searched and every point moves with the ego motion.
  options.min_estimated_motion = 1.0;
  const core::Points still = refine_flow_by_clusters(pos1, flow, pos2, options, &stats, &ego);
  EXPECT_EQ(stats.still_by_estimate, 2);
  EXPECT_LT(still.cwiseAbs().maxCoeff(), 1e-6f);

  // A cluster the estimate does not speak for (here the wall, as outside a network's field of view) is
  // searched whatever its flow; the box, informed, still keeps the ego motion.
  std::vector<std::uint8_t> informed(4500, 1);
  std::fill(informed.begin(), informed.begin() + 3000, 0);
  refine_flow_by_clusters(pos1, flow, pos2, options, &stats, &ego, &informed);
  EXPECT_EQ(stats.clusters, 2);
  EXPECT_EQ(stats.still_by_estimate, 1);
  informed.pop_back();
  EXPECT_THROW(refine_flow_by_clusters(pos1, flow, pos2, options, &stats, &ego, &informed), core::Error);

  // Without an ego motion there is nothing to keep: the threshold is not applied.
  refine_flow_by_clusters(pos1, flow, pos2, options, &stats);
  EXPECT_EQ(stats.still_by_estimate, 0);

  // max_extent: the wall (12 m wide) keeps the ego motion unsearched whatever its estimate says; the box (4 m)
  // is refined.
  ClusterRefinementOptions wide;
  wide.max_extent = 10.0;
  core::Points pushed = flow;
  pushed.topRows(3000).rowwise() = Eigen::RowVector3f(0.5f, 0.f, 0.f);
  const core::Points kept = refine_flow_by_clusters(pos1, pushed, pos2, wide, &stats, &ego);
  EXPECT_EQ(stats.still_by_extent, 1);
  EXPECT_LT(kept.topRows(3000).cwiseAbs().maxCoeff(), 1e-6f);
  EXPECT_LT((kept.bottomRows(1500) - truth_car).rowwise().norm().mean(), 0.03);
  wide.max_extent = 13.0;  // wider than the wall's diagonal (12.01 m)
  refine_flow_by_clusters(pos1, pushed, pos2, wide, &stats, &ego);
  EXPECT_EQ(stats.still_by_extent, 0);
}

// A car-sized box moving 1.8 m along its length in 0.1 s (rows 0-1499) and a pole that stands still (rows
// 1500-1799), each frame sampling the surfaces afresh; the sensor does not move.
struct CarAndPole {
  core::Points pos1 = core::Points(1800, 3), pos2 = core::Points(1800, 3);
  core::Points truth_car;  ///< [1500,3] the car's flow
  core::Points zero = core::Points::Zero(1800, 3);  ///< the flow estimate of the tests: none
  CarAndPole() {
    const Eigen::Vector3f car_lo(-2.f, -1.f, 0.2f), car_hi(2.f, 1.f, 1.6f);
    const Eigen::Vector3f pole_lo(-0.2f, 5.f, 0.f), pole_hi(0.2f, 5.4f, 3.f);
    const RigidMotion car_motion = test::yaw_motion(0.02f, Eigen::Vector3f(1.8f, 0.1f, 0.f));
    const core::Points car1 = box_surface(car_lo, car_hi, 1500, 2, 2);
    pos1 << car1, box_surface(pole_lo, pole_hi, 300, 5);
    pos2 << car_motion.apply(box_surface(car_lo, car_hi, 1500, 4, 2)), box_surface(pole_lo, pole_hi, 300, 6);
    truth_car = car_motion.apply(car1) - car1;
  }
};

TEST(ClusterRefinement, FindsAnObjectMovingBeyondIcpsReachFromTheFrameTwoClusters) {
  // From zero flow ICP's 1 m correspondence limit sees only a sliver of the car; the centroid of the frame-2
  // cluster gives ICP a start near the answer.
  const CarAndPole scene;
  const core::Points &pos1 = scene.pos1, &pos2 = scene.pos2, &truth_car = scene.truth_car, &zero = scene.zero;
  const RigidMotion ego;

  ClusterRefinementOptions options;
  ClusterRefinementStats stats;
  const core::Points refined = refine_flow_by_clusters(pos1, zero, pos2, options, &stats, &ego);
  EXPECT_LT((refined.topRows(1500) - truth_car).rowwise().norm().mean(), 0.03);
  EXPECT_EQ(stats.hypothesis_chosen, 1);
  EXPECT_LT(refined.bottomRows(300).cwiseAbs().maxCoeff(), 1e-6f);  // the pole keeps the ego motion

  options.search_radius = 0.0;  // from the estimate alone
  const core::Points local = refine_flow_by_clusters(pos1, zero, pos2, options, &stats, &ego);
  EXPECT_EQ(stats.hypothesis_chosen, 0);
  EXPECT_GT((local.topRows(1500) - truth_car).rowwise().norm().mean(), 0.5);
}

// Many small boxes, half of them moving: enough clusters for every thread to get several.
struct ManyClusters {
  core::Points pos1, pos2, flow;
  std::vector<RigidMotion> truth;
};

ManyClusters many_clusters(int points = 400) {
  ManyClusters m;
  const int boxes = 24;
  m.pos1.resize(boxes * points, 3);
  m.pos2.resize(boxes * points, 3);
  for (int b = 0; b < boxes; ++b) {
    const Eigen::Vector3f lo(6.f * static_cast<float>(b % 6), 6.f * static_cast<float>(b / 6), 0.2f);
    const Eigen::Vector3f hi = lo + Eigen::Vector3f(3.f, 1.5f, 1.4f);
    const RigidMotion motion =
        b % 2 ? test::yaw_motion(0.02f, Eigen::Vector3f(0.5f + 0.05f * static_cast<float>(b), 0.2f, 0.f)) : RigidMotion();
    m.truth.push_back(motion);
    m.pos1.middleRows(points * b, points) = box_surface(lo, hi, points, 10 + static_cast<std::uint64_t>(b), 2);
    m.pos2.middleRows(points * b, points) =
        motion.apply(box_surface(lo, hi, points, 100 + static_cast<std::uint64_t>(b), 2));
  }
  m.flow = core::Points::Zero(m.pos1.rows(), 3);
  return m;
}

TEST(ClusterRefinement, LeavesClustersTheEgoMotionExplainsUnsearched) {
  // The car (the ego motion leaves it far from frame 2) and the pole the ego motion explains (its two samplings a
  // few centimetres apart). With static_score the pole keeps the ego motion without a search, and the car is still
  // found; at 0 every cluster is searched, as before.
  const CarAndPole scene;
  const core::Points &pos1 = scene.pos1, &pos2 = scene.pos2, &truth_car = scene.truth_car, &zero = scene.zero;
  const RigidMotion ego;

  ClusterRefinementOptions options;
  ClusterRefinementStats stats;
  const core::Points searched = refine_flow_by_clusters(pos1, zero, pos2, options, &stats, &ego);
  EXPECT_EQ(stats.still_by_score, 0);
  options.static_score = 0.08;
  const core::Points quick = refine_flow_by_clusters(pos1, zero, pos2, options, &stats, &ego);
  EXPECT_EQ(stats.still_by_score, 1);  // the pole
  EXPECT_EQ(stats.clusters, 2);
  EXPECT_LT((quick.topRows(1500) - truth_car).rowwise().norm().mean(), 0.03);
  EXPECT_LT(quick.bottomRows(300).cwiseAbs().maxCoeff(), 1e-6f);
  EXPECT_TRUE(quick.isApprox(searched)) << "the search kept the pole's ego motion too";
  // A score above the car's own ego-motion score leaves the car at the ego motion: the rule is the score alone.
  options.static_score = 0.5;
  const core::Points lazy = refine_flow_by_clusters(pos1, zero, pos2, options, &stats, &ego);
  EXPECT_EQ(stats.still_by_score, 2);
  EXPECT_LT(lazy.cwiseAbs().maxCoeff(), 1e-6f);
  // Without an ego motion there is nothing to call explained: every cluster is searched.
  refine_flow_by_clusters(pos1, zero, pos2, options, &stats, nullptr);
  EXPECT_EQ(stats.still_by_score, 0);
}

TEST(ClusterRefinement, GivesTheSameFlowFromFramesClusteredBeforehand) {
  const ManyClusters m = many_clusters();
  const core::Points pos2 = m.pos2.topRows(m.pos2.rows() - 400);  // one box less, so the frames differ in size
  const RigidMotion ego;
  ClusterRefinementOptions options;
  options.max_registered_points = 200;
  ClusterRefinementStats own_stats, given_stats;
  const core::Points own = refine_flow_by_clusters(m.pos1, m.flow, pos2, options, &own_stats, &ego);
  const FrameClusters c1 = cluster_frame(m.pos1, options), c2 = cluster_frame(pos2, options);
  EXPECT_EQ(c1.labels, euclidean_clusters(m.pos1, options.cluster_radius, options.min_cluster_points));
  const PointIndex index2(pos2);
  ClusterFrames frames;
  frames.clusters1 = &c1;
  frames.clusters2 = &c2;
  frames.index2 = &index2;
  const core::Points given =
      refine_flow_by_clusters(m.pos1, m.flow, pos2, options, &given_stats, &ego, nullptr, &frames);
  EXPECT_EQ((own - given).cwiseAbs().maxCoeff(), 0.f);
  EXPECT_EQ(given_stats.clusters, own_stats.clusters);
  EXPECT_EQ(given_stats.icp_chosen, own_stats.icp_chosen);
  // Parts that are not of these frames, or of another linkage, are refused rather than used.
  ClusterFrames swapped = frames;
  swapped.clusters1 = &c2;
  swapped.clusters2 = &c1;
  EXPECT_THROW(refine_flow_by_clusters(m.pos1, m.flow, pos2, options, nullptr, &ego, nullptr, &swapped), core::Error);
  ClusterRefinementOptions wider = options;
  wider.cluster_radius = 2.0;
  EXPECT_THROW(refine_flow_by_clusters(m.pos1, m.flow, pos2, wider, nullptr, &ego, nullptr, &frames), core::Error);
  const PointIndex index1(m.pos1);
  ClusterFrames wrong_index;
  wrong_index.index2 = &index1;
  EXPECT_THROW(refine_flow_by_clusters(m.pos1, m.flow, pos2, options, nullptr, &ego, nullptr, &wrong_index),
               core::Error);
}

TEST(ClusterRefinement, TheEgoMotionExplainsThePoleButNotTheCar) {
  const CarAndPole scene;
  const RigidMotion ego;
  ClusterRefinementOptions options;
  options.static_score = 0.08;
  const std::vector<std::uint8_t> explained = explained_by_motion(scene.pos1, scene.pos2, ego, options);
  ASSERT_EQ(explained.size(), 1800u);
  EXPECT_EQ(std::count(explained.begin(), explained.begin() + 1500, 1), 0);  // the car moves 1.8 m
  EXPECT_EQ(std::count(explained.begin() + 1500, explained.end(), 1), 300);  // the pole stands
  // The refinement agrees: what is explained keeps the ego motion whatever the flow says.
  const core::Points noisy = core::Points::Constant(1800, 3, 0.3f);
  const core::Points refined = refine_flow_by_clusters(scene.pos1, noisy, scene.pos2, options, nullptr, &ego);
  EXPECT_LT(refined.bottomRows(300).cwiseAbs().maxCoeff(), 1e-6f);
  // Wider than max_extent counts as explained too; a car-sized extent limit leaves the car alone.
  options.max_extent = 3.0;
  const std::vector<std::uint8_t> wide = explained_by_motion(scene.pos1, scene.pos2, ego, options);
  EXPECT_EQ(std::count(wide.begin(), wide.begin() + 1500, 1), 1500);  // its 4.5 m diagonal
  options.max_extent = 0;
  // From clusters and an index made beforehand: the same.
  const FrameClusters c1 = cluster_frame(scene.pos1, options);
  const PointIndex index2(scene.pos2);
  ClusterFrames frames;
  frames.clusters1 = &c1;
  frames.index2 = &index2;
  EXPECT_EQ(explained_by_motion(scene.pos1, scene.pos2, ego, options, &frames), explained);
  options.static_score = 0;
  EXPECT_THROW(explained_by_motion(scene.pos1, scene.pos2, ego, options), core::ConfigError);
}

TEST(ClusterRefinement, GivesTheSameFlowOnAnyNumberOfThreads) {
  const ManyClusters m = many_clusters();
  const RigidMotion ego;
  ClusterRefinementStats one_stats, two_stats;
  omp_set_num_threads(1);
  const core::Points one = refine_flow_by_clusters(m.pos1, m.flow, m.pos2, {}, &one_stats, &ego);
  omp_set_num_threads(2);
  const core::Points two = refine_flow_by_clusters(m.pos1, m.flow, m.pos2, {}, &two_stats, &ego);
  EXPECT_EQ((one - two).cwiseAbs().maxCoeff(), 0.f);
  EXPECT_EQ(one_stats.clusters, 24);
  EXPECT_EQ(two_stats.clusters, one_stats.clusters);
  EXPECT_EQ(two_stats.icp_chosen, one_stats.icp_chosen);
  EXPECT_EQ(two_stats.ego_kept, one_stats.ego_kept);
  // And it is right: the moving boxes get their motion (to the few centimetres point-to-point ICP reaches on 400
  // resampled points; zero flow is 0.5 m or more off there), the still ones keep the ego motion.
  for (int b = 0; b < 24; ++b) {
    const core::Points p = m.pos1.middleRows(400 * b, 400);
    EXPECT_LT((two.middleRows(400 * b, 400) - (m.truth[static_cast<std::size_t>(b)].apply(p) - p)).rowwise().norm().mean(),
              0.06)
        << "box " << b;
  }
}

TEST(ClusterRefinement, RegistersLargeClustersOnAnEvenSubsetOfTheirPoints) {
  // Densely sampled boxes, registered on a quarter of their points.
  const ManyClusters m = many_clusters(2000);
  const RigidMotion ego;
  ClusterRefinementOptions few;
  few.max_registered_points = 500;
  ClusterRefinementStats stats;
  const core::Points all = refine_flow_by_clusters(m.pos1, m.flow, m.pos2, {}, nullptr, &ego);
  const core::Points some = refine_flow_by_clusters(m.pos1, m.flow, m.pos2, few, &stats, &ego);
  EXPECT_EQ(stats.points_refined, m.pos1.rows());  // every point still gets its cluster's motion
  for (int b = 0; b < 24; ++b) {
    const core::Points p = m.pos1.middleRows(2000 * b, 2000);
    const core::Points truth = m.truth[static_cast<std::size_t>(b)].apply(p) - p;
    const double error_all = (all.middleRows(2000 * b, 2000) - truth).rowwise().norm().mean();
    const double error_some = (some.middleRows(2000 * b, 2000) - truth).rowwise().norm().mean();
    // Fewer points resample each face more coarsely, and point-to-point ICP's bias grows: a few centimetres
    // here, against half a metre or more for zero flow on the moving boxes.
    EXPECT_LT(error_all, 0.03) << "box " << b;
    EXPECT_LT(error_some, 0.05) << "box " << b;
  }
  EXPECT_GT((all - some).cwiseAbs().maxCoeff(), 0.f);  // registered on other points, so not bit for bit
}

TEST(ClusterRefinement, SplitsACarDrivingPastAParkedOneIntoTwoMotions) {
  // A car driving 0.7 m along its length past a parked car 0.8 m beside it: at the 1.25 m linkage the two are
  // one cluster, and one motion explains neither. Frame 2 samples both afresh.
  const Eigen::Vector3f parked_lo(-2.f, 1.f, 0.2f), parked_hi(2.f, 2.8f, 1.5f);
  const Eigen::Vector3f moving_lo(-2.f, -1.6f, 0.2f), moving_hi(2.f, 0.2f, 1.5f);
  const RigidMotion drive = test::yaw_motion(0.f, Eigen::Vector3f(0.7f, 0.f, 0.f));
  const core::Points parked1 = box_surface(parked_lo, parked_hi, 1500, 11), moving1 = box_surface(moving_lo, moving_hi, 1500, 12);
  core::Points pos1(3000, 3), pos2(3000, 3);
  pos1 << parked1, moving1;
  pos2 << box_surface(parked_lo, parked_hi, 1500, 13), drive.apply(box_surface(moving_lo, moving_hi, 1500, 14));
  const std::vector<std::int32_t> linked = euclidean_clusters(pos1, 1.25, 10);
  ASSERT_EQ(*std::max_element(linked.begin(), linked.end()), 0);
  const core::Points zero = core::Points::Zero(3000, 3);
  const RigidMotion ego;
  const core::Points truth = drive.apply(moving1) - moving1;

  ClusterRefinementOptions options;
  options.split_depth = 2;
  ClusterRefinementStats stats;
  const core::Points refined = refine_flow_by_clusters(pos1, zero, pos2, options, &stats, &ego);
  EXPECT_GE(stats.split, 1);
  EXPECT_LT((refined.bottomRows(1500) - truth).rowwise().norm().mean(), 0.05);
  EXPECT_LT(refined.topRows(1500).rowwise().norm().mean(), 0.02);

  options.split_depth = 0;  // one motion for both: one of the two cars is wrong by its whole motion
  const core::Points merged = refine_flow_by_clusters(pos1, zero, pos2, options, &stats, &ego);
  const double moving_error = (merged.bottomRows(1500) - truth).rowwise().norm().mean();
  const double parked_error = merged.topRows(1500).rowwise().norm().mean();
  EXPECT_GT(std::max(moving_error, parked_error), 0.3);
}

TEST(ClusterRefinement, TheNonRigidStepKeepsALimbsSwingOnTopOfTheBodysMotion) {
  // A walker: a torso moving 0.15 m along x, and a leg that also swings 0.25 rad forward about the hip (0.9 m
  // up), its foot 0.22 m further than the torso. Frame 2 samples both afresh. One rigid motion cannot follow
  // the leg; the points' own pulls towards frame 2, smoothed over 0.25 m, can.
  const Eigen::Vector3f torso_lo(-0.15f, -0.2f, 0.9f), torso_hi(0.15f, 0.2f, 1.6f);
  const Eigen::Vector3f leg_lo(-0.07f, -0.1f, 0.f), leg_hi(0.07f, 0.1f, 0.9f);
  const Eigen::Vector3f step(0.15f, 0.f, 0.f), hip(0.f, 0.f, 0.9f);
  const Eigen::Matrix3f swing = Eigen::AngleAxisf(0.25f, Eigen::Vector3f::UnitY()).toRotationMatrix();
  const auto move_leg = [&](const core::Points& p) {
    core::Points out(p.rows(), 3);
    for (Eigen::Index i = 0; i < p.rows(); ++i) {
      out.row(i) = (swing * (p.row(i).transpose() - hip) + hip + step).transpose();
    }
    return out;
  };
  const core::Points torso1 = box_surface(torso_lo, torso_hi, 1200, 31), leg1 = box_surface(leg_lo, leg_hi, 1200, 32);
  core::Points pos1(2400, 3), pos2(2400, 3);
  pos1 << torso1, leg1;
  pos2 << (box_surface(torso_lo, torso_hi, 1200, 33).rowwise() + step.transpose()),
      move_leg(box_surface(leg_lo, leg_hi, 1200, 34));
  core::Points truth(2400, 3);
  truth << core::Points(torso1.rowwise() + step.transpose()) - torso1, move_leg(leg1) - leg1;
  const core::Points zero = core::Points::Zero(2400, 3);
  const RigidMotion ego;
  const auto errors = [&](const core::Points& flow) {
    return std::pair{(flow.topRows(1200) - truth.topRows(1200)).rowwise().norm().mean(),
                     (flow.bottomRows(1200) - truth.bottomRows(1200)).rowwise().norm().mean()};
  };
  ClusterRefinementStats stats;
  const auto [rigid_torso, rigid_leg] = errors(refine_flow_by_clusters(pos1, zero, pos2, {}, &stats, &ego));
  EXPECT_EQ(stats.nonrigid, 0);
  ClusterRefinementOptions options;
  options.nonrigid_extent = 1.5;
  const auto [torso, leg] = errors(refine_flow_by_clusters(pos1, zero, pos2, options, &stats, &ego));
  EXPECT_EQ(stats.nonrigid, 1);
  // The pull follows a limb's surface normals only (a shift along a face finds no nearer point), so it
  // recovers part of the swing: about a quarter of the leg's error here.
  EXPECT_GT(rigid_leg, 0.025) << rigid_leg;
  EXPECT_LT(leg, 0.85 * rigid_leg) << leg << " against " << rigid_leg;
  EXPECT_LT(torso, rigid_torso + 0.005) << torso << " against " << rigid_torso;
  // Wider than the limit (a car, a bus): one rigid motion, no pulls.
  options.nonrigid_extent = 0.3;
  refine_flow_by_clusters(pos1, zero, pos2, options, &stats, &ego);
  EXPECT_EQ(stats.nonrigid, 0);
}

TEST(ClusterRefinement, KeepsPointsOutsideClustersAndRejectsMismatchedSizes) {
  // Two isolated points (too small to form a cluster) keep their flow; an empty frame 2 changes nothing.
  core::Points pos1(2, 3), flow(2, 3);
  pos1 << 0, 0, 0, 10, 0, 0;
  flow << 0.1f, 0, 0, 0, 0.2f, 0;
  const core::Points pos2 = pos1;
  EXPECT_TRUE(refine_flow_by_clusters(pos1, flow, pos2).isApprox(flow));
  EXPECT_TRUE(refine_flow_by_clusters(pos1, flow, core::Points(0, 3)).isApprox(flow));
  EXPECT_THROW(refine_flow_by_clusters(pos1, core::Points(1, 3), pos2), core::Error);
}

}  // namespace
}  // namespace sceneflow::registration
