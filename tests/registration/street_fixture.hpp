#pragma once
// A straight street sampled as a LiDAR would see it from two sensor positions: two long walls along x, poles and
// parked boxes at irregular places along the kerbs, each frame sampling the surfaces afresh (its own seed) and
// keeping what lies within 40 m ahead or behind. Walls along the motion leave it unconstrained, the poles and box
// ends pin it down: the geometry that defeats ICP from the identity once the sensor moves metres between sweeps.

#include <Eigen/Core>
#include <random>
#include <vector>

#include "sceneflow/core/point_cloud.hpp"
#include "sceneflow/registration/rigid_motion.hpp"

namespace sceneflow::test {

// Points of the street's static surfaces in world coordinates (x along the street, z up), sampled with `seed`.
inline core::Points street_world(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  std::vector<Eigen::Vector3f> p;
  for (int i = 0; i < 6000; ++i) {  // walls at y = ±10 m, 0-4 m high, from x = -60 to 60 m
    p.emplace_back(-60.f + 120.f * u(rng), u(rng) < 0.5f ? -10.f : 10.f, 4.f * u(rng));
  }
  std::mt19937_64 layout(7);  // the same poles and boxes in every sampling
  std::uniform_real_distribution<float> along(-60.f, 60.f);
  for (int k = 0; k < 24; ++k) {  // poles: vertical lines of radius 0.1 m, 5 m high, at y = ±7 m
    const float x = along(layout), y = k % 2 == 0 ? -7.f : 7.f;
    for (int i = 0; i < 60; ++i) {
      const float a = 6.2832f * u(rng);
      p.emplace_back(x + 0.1f * std::cos(a), y + 0.1f * std::sin(a), 5.f * u(rng));
    }
  }
  for (int k = 0; k < 30; ++k) {  // parked boxes 4.5 x 1.8 x 1.5 m at y = ±5 m: their faces
    const float x = along(layout), y = k % 2 == 0 ? -5.f : 5.f;
    for (int i = 0; i < 400; ++i) {
      const int face = static_cast<int>(4 * u(rng)) % 4;
      const float s = u(rng), z = 1.5f * u(rng);
      if (face == 0) p.emplace_back(x - 2.25f, y - 0.9f + 1.8f * s, z);
      if (face == 1) p.emplace_back(x + 2.25f, y - 0.9f + 1.8f * s, z);
      if (face == 2) p.emplace_back(x - 2.25f + 4.5f * s, y - 0.9f, z);
      if (face == 3) p.emplace_back(x - 2.25f + 4.5f * s, y + 0.9f, z);
    }
  }
  core::Points out(static_cast<Eigen::Index>(p.size()), 3);
  for (std::size_t i = 0; i < p.size(); ++i) out.row(static_cast<Eigen::Index>(i)) = p[i].transpose();
  return out;
}

// The street seen by a sensor at `sensor_from_world`: the sampling of `seed`, within 40 m along x.
inline core::Points street_sweep(const registration::RigidMotion& sensor_from_world, std::uint64_t seed) {
  const core::Points seen = sensor_from_world.apply(street_world(seed));
  std::vector<Eigen::Index> keep;
  for (Eigen::Index i = 0; i < seen.rows(); ++i) {
    if (std::abs(seen(i, 0)) <= 40.f) keep.push_back(i);
  }
  core::Points out(static_cast<Eigen::Index>(keep.size()), 3);
  for (std::size_t k = 0; k < keep.size(); ++k) out.row(static_cast<Eigen::Index>(k)) = seen.row(keep[k]);
  return out;
}

}  // namespace sceneflow::test
