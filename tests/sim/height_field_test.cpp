#include "sceneflow/sim/height_field.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "sceneflow/core/error.hpp"
#include "sceneflow/sim/random.hpp"
#include "support/sim_reference.hpp"

namespace sceneflow::sim {
namespace {

using Eigen::Vector3d;

HeightField from_function(double x0, double y0, double cell, int nx, int ny, double (*f)(double, double)) {
  std::vector<double> h(static_cast<std::size_t>(nx + 1) * (ny + 1));
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) h[static_cast<std::size_t>(j) * (nx + 1) + i] = f(x0 + i * cell, y0 + j * cell);
  return HeightField(x0, y0, cell, nx, ny, std::move(h));
}

double plane(double x, double y) { return 0.05 * x - 0.02 * y + 0.3; }
double bumpy(double x, double y) { return 0.3 * std::sin(0.7 * x) * std::cos(0.5 * y) + 0.01 * x; }

TEST(HeightField, PlaneIsReproducedExactlyBetweenVertices) {
  const HeightField f = from_function(-10, -10, 1.5, 14, 14, plane);
  for (double x = -9.7; x < 10; x += 1.13)
    for (double y = -9.9; y < 10; y += 0.97) EXPECT_NEAR(f.height(x, y), plane(x, y), 1e-12);
}

TEST(HeightField, RayHitsPlaneAtAnalyticDistance) {
  const HeightField f = from_function(-20, -20, 1.0, 40, 40, plane);
  const Vector3d o(0.3, -0.4, 2.0);
  const Vector3d d = Vector3d(1.0, 0.4, -0.3).normalized();
  const auto hit = f.intersect(o, d, 0, 100);
  ASSERT_TRUE(hit);
  // z0 + t dz = 0.05 (x0 + t dx) - 0.02 (y0 + t dy) + 0.3
  const double t = (0.05 * o.x() - 0.02 * o.y() + 0.3 - o.z()) / (d.z() - 0.05 * d.x() + 0.02 * d.y());
  EXPECT_NEAR(hit->t, t, 1e-9);
  EXPECT_TRUE(hit->normal.isApprox(Vector3d(-0.05, 0.02, 1).normalized(), 1e-9));
}

TEST(HeightField, RandomRaysAgreeWithFineRayMarch) {
  const HeightField f = from_function(-30, -30, 0.5, 120, 120, bumpy);
  // Off the grid there is no ground: a surface far below never gets crossed.
  auto surface = [&f](double x, double y) { return f.contains(x, y) ? f.height(x, y) : -1e9; };
  Random rng(5);
  int hits = 0;
  for (int k = 0; k < 200; ++k) {
    const Vector3d o(rng.uniform(-10, 10), rng.uniform(-10, 10), rng.uniform(1.0, 3.0));
    const double az = rng.uniform(0, 6.283), el = rng.uniform(-0.6, -0.02);
    const Vector3d d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
    const auto hit = f.intersect(o, d, 0, 40);
    const auto ref = test::march_height(surface, o, d, 40, 0.01);
    ASSERT_EQ(hit.has_value(), ref.has_value()) << "ray " << k;
    if (hit) {
      EXPECT_NEAR(hit->t, *ref, 1e-6) << "ray " << k;
      ++hits;
    }
  }
  EXPECT_GT(hits, 150);
}

TEST(HeightField, UpwardRayAboveTheFieldMisses) {
  const HeightField f = from_function(-10, -10, 1.0, 20, 20, bumpy);
  EXPECT_FALSE(f.intersect(Vector3d(0, 0, 2), Vector3d(1, 0, 0.01).normalized(), 0, 100));
  EXPECT_FALSE(f.intersect(Vector3d(0, 0, 2), Vector3d(0, 0, 1), 0, 100));
}

TEST(HeightField, RayLeavingTheFootprintMisses) {
  const HeightField f = from_function(-5, -5, 1.0, 10, 10, plane);
  // Would meet the plane's continuation near x = 40, beyond the grid.
  EXPECT_FALSE(f.intersect(Vector3d(0, 0, 2.0), Vector3d(1, 0, -0.0355).normalized(), 0, 100));
}

TEST(HeightField, MismatchedHeightCountIsAConfigError) {
  EXPECT_THROW(HeightField(0, 0, 1.0, 2, 2, std::vector<double>(8)), core::ConfigError);
  EXPECT_THROW(HeightField(0, 0, 0.0, 2, 2, std::vector<double>(9)), core::ConfigError);
}

}  // namespace
}  // namespace sceneflow::sim
