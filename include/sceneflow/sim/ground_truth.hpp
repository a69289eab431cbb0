#pragma once
/// Exact scene flow between two sweeps, in the KITTI scene-flow convention.
///
/// For a point p1 of sweep 1 (sensor frame S1 at t1) on object o, with
/// world_from_object poses T_o(t) and world_from_sensor poses S(t):
///
///     p1 + flow = S(t2)^-1 * T_o(t2) * T_o(t1)^-1 * S(t1) * p1
///
/// i.e. the same surface point at t2, expressed in the sensor frame at t2.
/// Static surfaces (T_o constant) therefore move by the inverse ego motion
/// S(t2)^-1 S(t1). The rigid map is applied to the measured point, so range
/// noise is carried along rather than added to the flow.
///
/// With a rolling shutter, t1 and S(t1) are the point's own firing time and the sensor's pose then (the frame
/// the point is stored in), while t2 stays sweep 2's reference time (mid-sweep): p1 + flow is where the surface
/// point is at sweep 2's time, in the sensor frame of that time, whenever it was measured. So even a static
/// point's flow is not one rigid map of the sweep as recorded: a pipeline must deskew to recover it.

#include <cstdint>
#include <vector>

#include "sceneflow/core/point_cloud.hpp"
#include "sceneflow/sim/lidar.hpp"
#include "sceneflow/sim/ray_caster.hpp"
#include "sceneflow/sim/sensor_config.hpp"
#include "sceneflow/sim/world.hpp"

namespace sceneflow::sim {

/// The rigid map sensor-at-t1 -> sensor-at-t2 for points on shape `part` of `object`
/// (index into world.objects, -1 for the ground); see the equation above. T_o is World::part_pose, so a swinging
/// limb of an articulated object moves by its own motion.
Eigen::Isometry3d point_motion(const World& world, std::int32_t object, const Eigen::Isometry3d& world_from_sensor1,
                               double t1, const Eigen::Isometry3d& world_from_sensor2, double t2,
                               std::int32_t part = -1);

/// Flow of every point of `sweep1` to time t2, where the sensor sits at
/// `world_from_sensor2`. [N,3] float32.
core::Points scene_flow(const World& world, const Sweep& sweep1, const Eigen::Isometry3d& world_from_sensor2,
                        double t2);

/// Tolerance (metres) within which a point's position at t2 counts as the
/// surface a sensor ray meets: 5 cm plus 0.3 % of the range.
double visibility_tolerance(double range);

/// 1 for each point of `sweep1` whose surface at t2 the sensor at
/// `world_from_sensor2` cannot see: hidden behind something (or facing away),
/// beyond the range limits, or outside the beams' elevation fan. `snapshot2`
/// is the world at t2. Noise and dropout are not occlusion.
std::vector<std::int32_t> occlusion_at(const World& world, const Sweep& sweep1, const RayCaster& snapshot2,
                                       const SensorConfig& sensor, const Eigen::Isometry3d& world_from_sensor2,
                                       double t2);

/// Two sweeps at t and t + dt with full ground truth:
///   labels  (per pos1 point): "ground", "object_id", "class", "occluded", "moving";
///   labels2 (per pos2 point): "ground", "object_id", "class";
/// and with a rolling shutter, "time_us" in both: each point's firing time in microseconds from its sweep's.
/// Sweep k of the pair draws its noise from combine_seed(noise_seed, k).
/// Throws core::ConfigError ("dt") when dt <= 0.
core::FramePair simulate_pair(const World& world, const SensorConfig& sensor, double t, double dt,
                              std::uint64_t noise_seed);

/// The pair assembled from two existing sweeps (sweep2 later than sweep1),
/// with flow and occlusion computed against `snapshot2` (the world at sweep2.time).
core::FramePair make_frame_pair(const World& world, const SensorConfig& sensor, const Sweep& sweep1,
                                const Sweep& sweep2, const RayCaster& snapshot2);

}  // namespace sceneflow::sim
