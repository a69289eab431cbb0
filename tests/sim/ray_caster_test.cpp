#include "sceneflow/sim/ray_caster.hpp"

#include <gtest/gtest.h>

#include "sceneflow/sim/random.hpp"
#include "support/sim_reference.hpp"

namespace sceneflow::sim {
namespace {

using Eigen::Vector3d;

std::vector<PosedShape> random_scene(std::uint64_t seed, int count, double spread) {
  Random rng(seed);
  std::vector<PosedShape> shapes;
  for (int k = 0; k < count; ++k) {
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear() =
        Eigen::AngleAxisd(rng.uniform(0, 3.14), Vector3d(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)).normalized())
            .toRotationMatrix();
    pose.translation() = Vector3d(rng.uniform(-spread, spread), rng.uniform(-spread, spread), rng.uniform(-2, 6));
    const Vector3d size(rng.uniform(0.2, 3), rng.uniform(0.2, 3), rng.uniform(0.2, 3));
    const double kind = rng.uniform();
    Shape s = kind < 0.3   ? Shape::box(size, pose)
              : kind < 0.55 ? Shape::cylinder(size.x(), size.z(), pose)
              : kind < 0.8  ? Shape::ellipsoid(size, pose)
                            : Shape::rectangle(size.x(), size.y(), pose);
    shapes.push_back(PosedShape{s, pose, k});
  }
  return shapes;
}

TEST(RayCaster, GridAgreesWithBruteForceOnRandomScene) {
  const std::vector<PosedShape> shapes = random_scene(21, 300, 60);
  const RayCaster caster(shapes, nullptr, 4.0);
  Random rng(22);
  int hits = 0;
  for (int k = 0; k < 3000; ++k) {
    const Vector3d o(rng.uniform(-70, 70), rng.uniform(-70, 70), rng.uniform(-1, 5));
    const Vector3d d = Vector3d(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-0.3, 0.3)).normalized();
    const auto got = caster.cast(o, d, 1e-6, 150);
    const auto want = test::brute_force_cast(shapes, o, d, 150);
    ASSERT_EQ(got.has_value(), want.has_value()) << "ray " << k;
    if (got) {
      EXPECT_NEAR(got->t, want->first, 1e-9) << "ray " << k;
      EXPECT_EQ(got->shape, want->second) << "ray " << k;
      EXPECT_EQ(got->object, shapes[static_cast<std::size_t>(got->shape)].object);
      ++hits;
    }
  }
  EXPECT_GT(hits, 500);
}

TEST(RayCaster, AxisParallelAndVerticalRaysAgreeWithBruteForce) {
  const std::vector<PosedShape> shapes = random_scene(23, 100, 20);
  const RayCaster caster(shapes, nullptr, 3.0);
  Random rng(24);
  const Vector3d dirs[] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  for (int k = 0; k < 600; ++k) {
    const Vector3d o(rng.uniform(-25, 25), rng.uniform(-25, 25), rng.uniform(-3, 8));
    const Vector3d& d = dirs[k % 6];
    const auto got = caster.cast(o, d, 1e-6, 100);
    const auto want = test::brute_force_cast(shapes, o, d, 100);
    ASSERT_EQ(got.has_value(), want.has_value()) << "ray " << k;
    if (got) {
      EXPECT_NEAR(got->t, want->first, 1e-9);
    }
  }
}

TEST(RayCaster, GroundIsHitOnlyWhenNothingIsCloser) {
  std::vector<double> h(11 * 11, 0.0);
  auto ground = std::make_shared<HeightField>(-5, -5, 1.0, 10, 10, h);
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = Vector3d(3, 0, 0.5);
  const RayCaster caster({PosedShape{Shape::box(Vector3d(0.5, 0.5, 0.5), pose), pose, 0}}, ground);
  const Vector3d o(0, 0, 2);
  const auto open = caster.cast(o, Vector3d(0, 1, -1).normalized(), 1e-6, 50);
  ASSERT_TRUE(open);
  EXPECT_EQ(open->object, -1);
  EXPECT_NEAR(open->t, 2 * std::sqrt(2.0), 1e-9);
  const auto blocked = caster.cast(o, Vector3d(3, 0, -1.5).normalized(), 1e-6, 50);
  ASSERT_TRUE(blocked);
  EXPECT_EQ(blocked->object, 0);
}

TEST(RayCaster, EmptySceneNeverHits) {
  const RayCaster caster({}, nullptr);
  EXPECT_FALSE(caster.cast(Vector3d::Zero(), Vector3d::UnitX(), 0, 100));
}

}  // namespace
}  // namespace sceneflow::sim
