#include "sceneflow/sim/lidar.hpp"

#include <ATen/Parallel.h>

#include <cmath>
#include <optional>

#include "sceneflow/sim/random.hpp"

namespace sceneflow::sim {

using Eigen::Vector3d;

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

struct RayResult {
  Vector3d surface;
  float range = 0;  // measured (noisy) range; 0: no return
  float intensity = 0;
  std::int32_t object = -1;
  std::int32_t part = -1;
};
}  // namespace

double column_azimuth(int column, double azimuth_step_deg) {
  // Clockwise from behind, wrapped into (-pi, pi].
  double a = std::remainder(kPi - column * azimuth_step_deg * kDeg, 2 * kPi);
  if (a <= -kPi) a += 2 * kPi;
  return a;
}

Vector3d beam_direction(double elevation_deg, int column, double azimuth_step_deg) {
  const double e = elevation_deg * kDeg;
  const double a = kPi - column * azimuth_step_deg * kDeg;
  return Vector3d(std::cos(e) * std::cos(a), std::cos(e) * std::sin(a), std::sin(e));
}

core::PointCloud Sweep::cloud() const {
  core::PointCloud c;
  c.xyz = points;
  c.fields["intensity"] = intensity;
  std::vector<float> r(ring.begin(), ring.end());
  c.fields["ring"] = std::move(r);
  return c;
}

double column_time(int column, const SensorConfig& sensor, double time) {
  if (!sensor.rolling_shutter) return time;
  return time + (static_cast<double>(column) / sensor.columns() - 0.5) / sensor.rate_hz;
}

Sweep cast_sweep(const World& world, const RayCaster& snapshot, const SensorConfig& sensor,
                 const Eigen::Isometry3d& world_from_sensor, double time, std::uint64_t noise_seed,
                 double azimuth_limit_deg) {
  sensor.validate();
  const std::vector<double> elevations = sensor.beam_elevations_deg();
  const int beams = static_cast<int>(elevations.size());
  const int columns = sensor.columns();
  const std::int64_t rays = static_cast<std::int64_t>(beams) * columns;
  const bool beam_major = sensor.scan_order == ScanOrder::kBeamMajor;
  const bool rolling = sensor.rolling_shutter;

  std::vector<char> column_used(static_cast<std::size_t>(columns), 1);
  if (azimuth_limit_deg < 180.0) {
    for (int c = 0; c < columns; ++c) {
      column_used[static_cast<std::size_t>(c)] =
          std::abs(column_azimuth(c, sensor.azimuth_step_deg)) <= azimuth_limit_deg * kDeg ? 1 : 0;
    }
  }
  // With a rolling shutter each column has its own sensor pose, and the moving objects are placed at its time
  // over the static world's one snapshot.
  std::vector<Eigen::Isometry3d> column_pose;
  std::optional<RayCaster> static_world;
  if (rolling) {
    column_pose.resize(static_cast<std::size_t>(columns));
    for (int c = 0; c < columns; ++c) {
      column_pose[static_cast<std::size_t>(c)] =
          world.sensor_pose(column_time(c, sensor, time), sensor.mount_height_m);
    }
    static_world.emplace(world.snapshot(time, World::Part::kStatic));
  }
  std::vector<RayResult> results(static_cast<std::size_t>(rays));
  // Ray k = (beam, column) from the sensor at `pose` into `fixed` and, when given, `moving`.
  const auto cast_ray = [&](std::int64_t k, int beam, int column, const Eigen::Isometry3d& pose,
                            const RayCaster& fixed, const RayCaster* moving) {
    const Vector3d origin = pose.translation();
    const Vector3d dir = pose.linear() * beam_direction(elevations[static_cast<std::size_t>(beam)], column,
                                                        sensor.azimuth_step_deg);
    Random rng(combine_seed(noise_seed, static_cast<std::uint64_t>(k)));
    const double noise = sensor.range_noise_m > 0 ? rng.normal(0.0, sensor.range_noise_m) : 0.0;
    const bool dropped = sensor.dropout > 0 && rng.bernoulli(sensor.dropout);
    if (dropped) return;
    auto hit = fixed.cast(origin, dir, 1e-6, sensor.max_range_m);
    if (moving) {
      if (auto nearer = moving->cast(origin, dir, 1e-6, hit ? hit->t : sensor.max_range_m)) hit = nearer;
    }
    if (!hit || hit->t < sensor.min_range_m) return;
    RayResult& r = results[static_cast<std::size_t>(k)];
    const double measured = std::max(hit->t + noise, 1e-3);
    r.range = static_cast<float>(measured);
    r.surface = origin + hit->t * dir;
    r.object = hit->object;
    r.part = hit->part;
    const float reflectivity =
        hit->object >= 0 ? world.objects[static_cast<std::size_t>(hit->object)].reflectivity
                         : (world.ground_class(r.surface.x(), r.surface.y()) == SemanticClass::kRoad
                                ? world.road_reflectivity
                                : world.terrain_reflectivity);
    const double cos_incidence = std::abs(hit->normal.dot(dir));
    r.intensity = static_cast<float>(std::round(255.0 * reflectivity * (0.25 + 0.75 * cos_incidence)));
  };
  const auto ray_index = [&](int beam, int column) {
    return beam_major ? static_cast<std::int64_t>(beam) * columns + column
                      : static_cast<std::int64_t>(column) * beams + beam;
  };
  if (rolling) {
    at::parallel_for(0, columns, 16, [&](std::int64_t begin, std::int64_t end) {
      for (std::int64_t c = begin; c < end; ++c) {
        const int column = static_cast<int>(c);
        if (!column_used[static_cast<std::size_t>(column)]) continue;
        const RayCaster moving = world.snapshot(column_time(column, sensor, time), World::Part::kMoving);
        for (int beam = 0; beam < beams; ++beam) {
          cast_ray(ray_index(beam, column), beam, column, column_pose[static_cast<std::size_t>(column)],
                   *static_world, &moving);
        }
      }
    });
  } else {
    at::parallel_for(0, rays, 2048, [&](std::int64_t begin, std::int64_t end) {
      for (std::int64_t k = begin; k < end; ++k) {
        const int beam = static_cast<int>(beam_major ? k / columns : k % beams);
        const int column = static_cast<int>(beam_major ? k % columns : k / beams);
        if (!column_used[static_cast<std::size_t>(column)]) continue;
        cast_ray(k, beam, column, world_from_sensor, snapshot, nullptr);
      }
    });
  }

  Sweep s;
  s.world_from_sensor = world_from_sensor;
  s.time = time;
  s.column_world_from_sensor = std::move(column_pose);
  std::int64_t n = 0;
  for (const RayResult& r : results) n += r.range > 0 ? 1 : 0;
  s.points.resize(n, 3);
  s.ring.resize(static_cast<std::size_t>(n));
  s.column.resize(s.ring.size());
  s.object.resize(s.ring.size());
  s.part.resize(s.ring.size());
  s.object_id.resize(s.ring.size());
  s.semantic.resize(s.ring.size());
  s.ground.resize(s.ring.size());
  s.intensity.resize(s.ring.size());
  s.surface.resize(s.ring.size());
  s.point_time.resize(s.ring.size());
  std::size_t i = 0;
  for (std::int64_t k = 0; k < rays; ++k) {
    const RayResult& r = results[static_cast<std::size_t>(k)];
    if (!(r.range > 0)) continue;
    const int beam = static_cast<int>(beam_major ? k / columns : k % beams);
    const int column = static_cast<int>(beam_major ? k % columns : k / beams);
    const Vector3d local = beam_direction(elevations[static_cast<std::size_t>(beam)], column, sensor.azimuth_step_deg);
    s.points.row(static_cast<Eigen::Index>(i)) = (static_cast<double>(r.range) * local).cast<float>().transpose();
    s.ring[i] = beam;
    s.column[i] = column;
    s.object[i] = r.object;
    s.part[i] = r.part;
    if (r.object >= 0) {
      const WorldObject& o = world.objects[static_cast<std::size_t>(r.object)];
      s.object_id[i] = o.id;
      s.semantic[i] = static_cast<std::int32_t>(o.semantic);
      s.ground[i] = o.ground ? 1 : 0;
    } else {
      s.object_id[i] = 0;
      s.semantic[i] = static_cast<std::int32_t>(world.ground_class(r.surface.x(), r.surface.y()));
      s.ground[i] = 1;
    }
    s.intensity[i] = r.intensity;
    s.surface[i] = r.surface;
    s.point_time[i] = column_time(column, sensor, time);
    ++i;
  }
  return s;
}

Sweep cast_sweep(const World& world, const SensorConfig& sensor, double time, std::uint64_t noise_seed,
                 double azimuth_limit_deg) {
  const RayCaster snapshot = world.snapshot(time);
  return cast_sweep(world, snapshot, sensor, world.sensor_pose(time, sensor.mount_height_m), time, noise_seed,
                    azimuth_limit_deg);
}

}  // namespace sceneflow::sim
