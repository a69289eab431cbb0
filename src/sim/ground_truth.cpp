#include "sceneflow/sim/ground_truth.hpp"

#include <ATen/Parallel.h>

#include <cmath>
#include <optional>
#include <fmt/core.h>

#include "sceneflow/core/error.hpp"
#include "sceneflow/sim/random.hpp"

namespace sceneflow::sim {

using Eigen::Isometry3d;
using Eigen::Vector3d;

Isometry3d point_motion(const World& world, std::int32_t object, const Isometry3d& world_from_sensor1, double t1,
                        const Isometry3d& world_from_sensor2, double t2, std::int32_t part) {
  Isometry3d world_motion = Isometry3d::Identity();
  if (object >= 0) {
    const WorldObject& o = world.objects[static_cast<std::size_t>(object)];
    if (o.trajectory.moving()) world_motion = world.part_pose(o, part, t2) * world.part_pose(o, part, t1).inverse();
  }
  return world_from_sensor2.inverse() * world_motion * world_from_sensor1;
}

core::Points scene_flow(const World& world, const Sweep& sweep1, const Isometry3d& world_from_sensor2, double t2) {
  const std::int64_t n = sweep1.size();
  core::Points flow(n, 3);
  const auto apply = [&](std::int64_t i, const Isometry3d& m) {
    const Vector3d p = sweep1.points.row(i).transpose().cast<double>();
    flow.row(i) = (m * p - p).cast<float>().transpose();
  };
  if (sweep1.column_world_from_sensor.empty()) {
    // One rigid map per object; the static ones share the ego-motion map.
    std::vector<Isometry3d> motion(world.objects.size() + 1);
    motion[0] = point_motion(world, -1, sweep1.world_from_sensor, sweep1.time, world_from_sensor2, t2);
    for (std::size_t o = 0; o < world.objects.size(); ++o) {
      motion[o + 1] = world.objects[o].trajectory.moving()
                          ? point_motion(world, static_cast<std::int32_t>(o), sweep1.world_from_sensor, sweep1.time,
                                         world_from_sensor2, t2)
                          : motion[0];
    }
    for (std::int64_t i = 0; i < n; ++i) {
      const std::size_t k = static_cast<std::size_t>(i);
      const std::int32_t o = sweep1.object[k];
      if (o >= 0 && world.objects[static_cast<std::size_t>(o)].articulated()) {  // each limb its own motion
        apply(i, point_motion(world, o, sweep1.world_from_sensor, sweep1.time, world_from_sensor2, t2, sweep1.part[k]));
        continue;
      }
      apply(i, motion[static_cast<std::size_t>(o + 1)]);
    }
    return flow;
  }
  // Rolling shutter: each point from its own firing time and sensor pose. The static world's map is one per
  // column; a moving object's depends on the point's time.
  std::vector<std::optional<Isometry3d>> static_motion(sweep1.column_world_from_sensor.size());
  for (std::int64_t i = 0; i < n; ++i) {
    const std::size_t k = static_cast<std::size_t>(i);
    const std::int32_t o = sweep1.object[k];
    if (o >= 0 && world.objects[static_cast<std::size_t>(o)].trajectory.moving()) {
      apply(i, point_motion(world, o, sweep1.sensor_pose_of(k), sweep1.point_time[k], world_from_sensor2, t2,
                            sweep1.part[k]));
      continue;
    }
    std::optional<Isometry3d>& m = static_motion[static_cast<std::size_t>(sweep1.column[k])];
    if (!m) m = point_motion(world, -1, sweep1.sensor_pose_of(k), sweep1.point_time[k], world_from_sensor2, t2);
    apply(i, *m);
  }
  return flow;
}

double visibility_tolerance(double range) { return 0.05 + 0.003 * range; }

std::vector<std::int32_t> occlusion_at(const World& world, const Sweep& sweep1, const RayCaster& snapshot2,
                                       const SensorConfig& sensor, const Isometry3d& world_from_sensor2, double t2) {
  const std::int64_t n = sweep1.size();
  std::vector<std::int32_t> occluded(static_cast<std::size_t>(n), 0);
  std::vector<Isometry3d> world_motion(world.objects.size() + 1, Isometry3d::Identity());
  for (std::size_t o = 0; o < world.objects.size(); ++o) {
    const WorldObject& obj = world.objects[o];
    if (obj.trajectory.moving()) world_motion[o + 1] = world.object_pose(obj, t2) * world.object_pose(obj, sweep1.time).inverse();
  }
  const std::vector<double> elevations = sensor.beam_elevations_deg();
  double e_hi = -90, e_lo = 90;
  for (double e : elevations) {
    e_hi = std::max(e_hi, e);
    e_lo = std::min(e_lo, e);
  }
  // Half a beam gap beyond the outer beams still counts as inside the fan.
  const double pad = elevations.size() > 1 ? 0.5 * (e_hi - e_lo) / (elevations.size() - 1) : 0.5;
  constexpr double kDeg = 3.14159265358979323846 / 180.0;
  const double sin_hi = std::sin(std::min(89.9, e_hi + pad) * kDeg);
  const double sin_lo = std::sin(std::max(-89.9, e_lo - pad) * kDeg);
  const Vector3d origin = world_from_sensor2.translation();
  const Isometry3d sensor2_from_world = world_from_sensor2.inverse();
  const bool rolling = !sweep1.column_world_from_sensor.empty();

  at::parallel_for(0, n, 1024, [&](std::int64_t begin, std::int64_t end) {
    for (std::int64_t i = begin; i < end; ++i) {
      const std::size_t k = static_cast<std::size_t>(i);
      const std::int32_t o = sweep1.object[k];
      // A rolling-shutter point was hit at its own time, and a limb moves on its own: such points move from
      // their own time by their own part's motion.
      const WorldObject* obj = o >= 0 ? &world.objects[static_cast<std::size_t>(o)] : nullptr;
      const bool own = obj != nullptr && obj->trajectory.moving() && (rolling || obj->articulated());
      const Vector3d q = own ? Vector3d(world.part_pose(*obj, sweep1.part[k], t2) *
                                        (world.part_pose(*obj, sweep1.part[k], sweep1.point_time[k]).inverse() *
                                         sweep1.surface[k]))
                             : Vector3d(world_motion[static_cast<std::size_t>(o + 1)] * sweep1.surface[k]);
      const Vector3d v = q - origin;
      const double r = v.norm();
      bool visible = r >= sensor.min_range_m && r <= sensor.max_range_m && r > 1e-9;
      if (visible) {
        const double s = (sensor2_from_world.linear() * v).z() / r;  // sin(elevation) in the sensor frame
        visible = s <= sin_hi && s >= sin_lo;
      }
      if (visible) {
        const double tol = visibility_tolerance(r);
        const auto hit = snapshot2.cast(origin, v / r, 1e-6, r + tol);
        visible = hit && hit->t >= r - tol;
      }
      occluded[k] = visible ? 0 : 1;
    }
  });
  return occluded;
}

namespace {

// A rolling-shutter sweep's point times as labels: microseconds from the sweep's time.
std::vector<std::int32_t> time_labels(const Sweep& sweep) {
  std::vector<std::int32_t> out(sweep.point_time.size());
  for (std::size_t i = 0; i < out.size(); ++i) {
    out[i] = static_cast<std::int32_t>(std::lround((sweep.point_time[i] - sweep.time) * 1e6));
  }
  return out;
}

}  // namespace

core::FramePair make_frame_pair(const World& world, const SensorConfig& sensor, const Sweep& sweep1,
                                const Sweep& sweep2, const RayCaster& snapshot2) {
  core::FramePair pair;
  pair.pos1 = sweep1.points;
  pair.pos2 = sweep2.points;
  pair.flow = scene_flow(world, sweep1, sweep2.world_from_sensor, sweep2.time);
  pair.labels["ground"] = sweep1.ground;
  pair.labels["object_id"] = sweep1.object_id;
  pair.labels["class"] = sweep1.semantic;
  pair.labels["occluded"] = occlusion_at(world, sweep1, snapshot2, sensor, sweep2.world_from_sensor, sweep2.time);
  std::vector<std::int32_t> moving(sweep1.object.size(), 0);
  for (std::size_t i = 0; i < moving.size(); ++i) {
    const std::int32_t o = sweep1.object[i];
    moving[i] = o >= 0 && world.objects[static_cast<std::size_t>(o)].trajectory.moving() ? 1 : 0;
  }
  pair.labels["moving"] = std::move(moving);
  if (!sweep1.column_world_from_sensor.empty()) pair.labels["time_us"] = time_labels(sweep1);
  if (!sweep2.column_world_from_sensor.empty()) pair.labels2["time_us"] = time_labels(sweep2);
  pair.labels2["ground"] = sweep2.ground;
  pair.labels2["object_id"] = sweep2.object_id;
  pair.labels2["class"] = sweep2.semantic;
  pair.ego_motion = (sweep2.world_from_sensor.inverse() * sweep1.world_from_sensor).matrix();
  pair.dt = sweep2.time - sweep1.time;
  return pair;
}

core::FramePair simulate_pair(const World& world, const SensorConfig& sensor, double t, double dt,
                              std::uint64_t noise_seed) {
  if (!(dt > 0.0) || !std::isfinite(dt)) throw core::ConfigError("dt", fmt::format("must be > 0, got {}", dt));
  sensor.validate();
  const RayCaster snapshot1 = world.snapshot(t);
  const RayCaster snapshot2 = world.snapshot(t + dt);
  const Sweep s1 = cast_sweep(world, snapshot1, sensor, world.sensor_pose(t, sensor.mount_height_m), t,
                              combine_seed(noise_seed, 0));
  const Sweep s2 = cast_sweep(world, snapshot2, sensor, world.sensor_pose(t + dt, sensor.mount_height_m), t + dt,
                              combine_seed(noise_seed, 1));
  return make_frame_pair(world, sensor, s1, s2, snapshot2);
}

}  // namespace sceneflow::sim
