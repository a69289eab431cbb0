#include "sceneflow/data/transforms.hpp"

#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <set>

#include "sceneflow/core/error.hpp"

namespace sceneflow::data {
namespace {

Points random_points(std::int64_t n, std::uint64_t seed, float extent = 10.f) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(-extent, extent);
  Points p(n, 3);
  for (std::int64_t i = 0; i < n; ++i) p.row(i) << u(rng), u(rng), u(rng);
  return p;
}

// A tilted ground plane z = 0.05 x - 1.7 with noise, plus boxes of obstacle points above it.
Points scene_with_ground(std::int64_t ground, std::int64_t obstacles, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(-20.f, 20.f);
  std::normal_distribution<float> noise(0.f, 0.02f);
  std::uniform_real_distribution<float> h(0.5f, 2.5f);
  Points p(ground + obstacles, 3);
  for (std::int64_t i = 0; i < ground; ++i) {
    const float x = u(rng), y = u(rng);
    p.row(i) << x, y, 0.05f * x - 1.7f + noise(rng);
  }
  for (std::int64_t i = 0; i < obstacles; ++i) {
    const float x = u(rng), y = u(rng);
    p.row(ground + i) << x, y, 0.05f * x - 1.7f + h(rng);
  }
  return p;
}

TEST(AboveHeight, KeepsStrictlyHigherPoints) {
  Points p(4, 3);
  p << 0, 0, -2, 0, 0, -1.4f, 0, 0, -1.39f, 0, 0, 5;
  EXPECT_EQ(above_height(p, -1.4f), (Indices{2, 3}));
}

TEST(FitGroundPlane, RecoversTiltedPlaneAmongObstacles) {
  const Points p = scene_with_ground(3000, 1000, 7);
  RansacOptions options;
  options.candidate_max_z = 5.f;
  const Plane plane = fit_ground_plane(p, options);
  // Reference: z = 0.05 x - 1.7  <=>  (-0.05, 0, 1)·p + 1.7 = 0, normalised.
  const Eigen::Vector3f expected = Eigen::Vector3f(-0.05f, 0.f, 1.f).normalized();
  EXPECT_GT(plane.normal.dot(expected), 0.9999f);
  EXPECT_NEAR(plane.offset, 1.7f / Eigen::Vector3f(-0.05f, 0.f, 1.f).norm(), 0.01f);
  const Indices kept = off_plane(p, plane, 0.15f);
  ASSERT_EQ(kept.size(), 1000u);
  EXPECT_EQ(kept.front(), 3000);
}

TEST(FitGroundPlane, FindsTheSamePlaneOnAnyNumberOfThreads) {
  const Points p = scene_with_ground(30000, 10000, 8);
  RansacOptions options;
  options.candidate_max_z = 5.f;
  omp_set_num_threads(1);
  const Plane one = fit_ground_plane(p, options);
  omp_set_num_threads(2);
  const Plane two = fit_ground_plane(p, options);
  EXPECT_EQ(one.normal, two.normal);
  EXPECT_EQ(one.offset, two.offset);
}

TEST(FitGroundPlane, RejectsTooFewCandidates) {
  Points p(2, 3);
  p << 0, 0, -2, 1, 0, -2;
  EXPECT_THROW(fit_ground_plane(p), core::Error);
}

TEST(WithinRange, UsesHorizontalDistance) {
  Points p(3, 3);
  p << 3, 4, 100, 0.5f, 0, 0, 30, 40, 0;
  EXPECT_EQ(within_range(p, 1.f, 10.f), (Indices{0}));
}

TEST(WithinAzimuth, KeepsTheForwardFieldOfViewInclusively) {
  Points p(6, 3);
  // ahead, 44 deg left, exactly 45 deg right, 46 deg left, behind, straight left
  p << 10, 0, 0, 1, 0.9657f, 5, 1, -1, 0, 1, 1.0355f, 0, -5, 0.1f, 0, 0, 3, 0;
  EXPECT_EQ(within_azimuth(p, 90.0), (Indices{0, 1, 2}));
  EXPECT_EQ(within_azimuth(p, 181.0), (Indices{0, 1, 2, 3, 5}));
  EXPECT_EQ(within_azimuth(p, 360.0), (Indices{0, 1, 2, 3, 4, 5}));
  EXPECT_THROW(within_azimuth(p, 0.0), core::Error);
}

TEST(WithinBox, IsInclusive) {
  Points p(3, 3);
  p << 1, 1, 1, 1.0001f, 0, 0, -1, -1, -1;
  EXPECT_EQ(within_box(p, Eigen::Vector3f(-1, -1, -1), Eigen::Vector3f(1, 1, 1)), (Indices{0, 2}));
}

TEST(RandomSubsample, DrawsDistinctIndicesWhenEnoughPoints) {
  std::mt19937_64 rng(3);
  const Indices idx = random_subsample(100, 40, rng);
  ASSERT_EQ(idx.size(), 40u);
  EXPECT_EQ(std::set<std::int64_t>(idx.begin(), idx.end()).size(), 40u);
  EXPECT_TRUE(std::all_of(idx.begin(), idx.end(), [](std::int64_t i) { return i >= 0 && i < 100; }));
}

TEST(RandomSubsample, PadsWithRepeatsAfterEveryPointOnce) {
  std::mt19937_64 rng(3);
  const Indices idx = random_subsample(5, 12, rng);
  ASSERT_EQ(idx.size(), 12u);
  EXPECT_EQ(std::set<std::int64_t>(idx.begin(), idx.begin() + 5), (std::set<std::int64_t>{0, 1, 2, 3, 4}));
  EXPECT_TRUE(std::all_of(idx.begin() + 5, idx.end(), [](std::int64_t i) { return i >= 0 && i < 5; }));
}

TEST(RandomSubsample, IsDeterministicForSeed) {
  std::mt19937_64 a(11), b(11);
  EXPECT_EQ(random_subsample(1000, 100, a), random_subsample(1000, 100, b));
}

TEST(RandomSubsample, EmptyCloudIsAnError) {
  std::mt19937_64 rng(0);
  EXPECT_THROW(random_subsample(0, 3, rng), core::Error);
  EXPECT_TRUE(random_subsample(0, 0, rng).empty());
}

// Naive reference: O(n * size) with the distance to the chosen set recomputed from scratch.
Indices reference_fps(const Points& p, std::int64_t n) {
  Indices chosen{0};
  while (static_cast<std::int64_t>(chosen.size()) < n) {
    std::int64_t best = 0;
    double best_d = -1;
    for (std::int64_t i = 0; i < p.rows(); ++i) {
      double d = 1e300;
      for (std::int64_t c : chosen) d = std::min(d, static_cast<double>((p.row(i) - p.row(c)).squaredNorm()));
      if (d > best_d) {
        best_d = d;
        best = i;
      }
    }
    chosen.push_back(best);
  }
  return chosen;
}

TEST(FarthestPointSubsample, MatchesNaiveReference) {
  const Points p = random_points(300, 5);
  EXPECT_EQ(farthest_point_subsample(p, 40), reference_fps(p, 40));
}

TEST(FarthestPointSubsample, TiesPickLowestIndex) {
  Points p(4, 3);
  p << 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 0, 0.5f;
  // From index 0, points 1 and 2 are equally far: 1 wins; then 2 (distance 1) beats 3 (0.5).
  EXPECT_EQ(farthest_point_subsample(p, 3), (Indices{0, 1, 2}));
}

TEST(FarthestPointSubsample, RepeatsOrderCyclicallyWhenAskedForMore) {
  Points p(3, 3);
  p << 0, 0, 0, 5, 0, 0, 1, 0, 0;
  EXPECT_EQ(farthest_point_subsample(p, 7), (Indices{0, 1, 2, 0, 1, 2, 0}));
}

TEST(Centroid, IsMeanAndZeroForEmpty) {
  Points p(2, 3);
  p << 1, 2, 3, 3, 4, 5;
  EXPECT_TRUE(centroid(p).isApprox(Eigen::Vector3f(2, 3, 4)));
  EXPECT_TRUE(centroid(Points(0, 3)).isZero());
  translate(p, -centroid(p));
  EXPECT_TRUE(centroid(p).isZero(1e-6f));
}

TEST(ParseGroundRemoval, NamesKeyOnUnknownMethod) {
  EXPECT_EQ(parse_ground_removal("ransac"), GroundRemoval::kRansac);
  try {
    parse_ground_removal("plane", "eval.ground");
    FAIL();
  } catch (const core::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("eval.ground: unknown ground removal 'plane'"), std::string::npos);
  }
}

TEST(RemoveGround, PairByLabelsKeepsFlowAndLabelsAligned) {
  core::FramePair pair;
  pair.pos1 = random_points(4, 1);
  pair.pos2 = random_points(3, 2);
  pair.flow = Points::Zero(4, 3);
  pair.flow->col(0) << 0, 1, 2, 3;
  pair.labels["ground"] = {1, 0, 1, 0};
  pair.labels["object_id"] = {7, 8, 9, 10};
  pair.labels2["ground"] = {0, 1, 1};
  GroundRemovalOptions options;
  options.method = GroundRemoval::kLabels;
  const core::FramePair out = remove_ground(pair, options);
  ASSERT_EQ(out.pos1.rows(), 2);
  ASSERT_EQ(out.pos2.rows(), 1);
  EXPECT_EQ((*out.flow)(0, 0), 1.f);
  EXPECT_EQ((*out.flow)(1, 0), 3.f);
  EXPECT_EQ(out.labels.at("object_id"), (std::vector<std::int32_t>{8, 10}));
  EXPECT_TRUE(out.pos2.row(0).isApprox(pair.pos2.row(0)));
}

TEST(RemoveGround, LabelsMethodWithoutLabelsIsAnError) {
  core::FramePair pair;
  pair.pos1 = random_points(4, 1);
  pair.pos2 = random_points(4, 2);
  GroundRemovalOptions options;
  options.method = GroundRemoval::kLabels;
  EXPECT_THROW(remove_ground(pair, options), core::Error);
}

TEST(RemoveGround, CloudByHeightKeepsFields) {
  core::PointCloud cloud;
  cloud.xyz.resize(3, 3);
  cloud.xyz << 0, 0, -1.7f, 0, 0, 0.2f, 0, 0, -1.5f;
  cloud.fields["intensity"] = {1, 2, 3};
  const core::PointCloud out = remove_ground(cloud, GroundRemovalOptions{});
  ASSERT_EQ(out.size(), 1);
  EXPECT_EQ(out.fields.at("intensity"), (std::vector<float>{2}));
}

TEST(NearestIndices, AreTheNClosestPointsInIndexOrder) {
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<float> u(-5.f, 5.f);
  Points p(300, 3);
  for (Eigen::Index i = 0; i < p.rows(); ++i) p.row(i) << u(rng), u(rng), u(rng);
  const Eigen::Vector3f centre(1.f, -0.5f, 0.2f);
  const Indices got = nearest_indices(p, centre, 40);
  // Brute force: sort every index by distance, keep 40, sort by index.
  Indices all(300);
  std::iota(all.begin(), all.end(), 0);
  std::stable_sort(all.begin(), all.end(), [&](std::int64_t a, std::int64_t b) {
    return (p.row(a).transpose() - centre).squaredNorm() < (p.row(b).transpose() - centre).squaredNorm();
  });
  Indices expected(all.begin(), all.begin() + 40);
  std::sort(expected.begin(), expected.end());
  EXPECT_EQ(got, expected);
  EXPECT_EQ(nearest_indices(p.topRows(3), centre, 5), (Indices{0, 1, 2, 0, 1}));
  EXPECT_THROW(nearest_indices(Points(0, 3), centre, 2), core::Error);
  EXPECT_TRUE(nearest_indices(Points(0, 3), centre, 0).empty());
}

TEST(NearestIndices, BreakTiesByTheLowerIndex) {
  // Points on a grid of integer coordinates: many share a distance, and the n-th nearest falls among such ties.
  Points p(343, 3);
  for (Eigen::Index i = 0; i < p.rows(); ++i) {
    p.row(i) << static_cast<float>(i % 7) - 3.f, static_cast<float>(i / 7 % 7) - 3.f, static_cast<float>(i / 49) - 3.f;
  }
  const Eigen::Vector3f centre = Eigen::Vector3f::Zero();
  for (const std::int64_t n : {1, 5, 7, 20, 33, 100, 342}) {
    Indices all(343);
    std::iota(all.begin(), all.end(), 0);
    std::stable_sort(all.begin(), all.end(), [&](std::int64_t a, std::int64_t b) {
      return (p.row(a).transpose() - centre).squaredNorm() < (p.row(b).transpose() - centre).squaredNorm();
    });
    Indices expected(all.begin(), all.begin() + n);
    std::sort(expected.begin(), expected.end());
    EXPECT_EQ(nearest_indices(p, centre, n), expected) << "n = " << n;
  }
}

}  // namespace
}  // namespace sceneflow::data
