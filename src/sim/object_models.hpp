#pragma once
// Shape assemblies for the things in a driving world, each in its object
// frame (x forward, y left, z up, origin on the ground at the footprint centre).

#include <vector>

#include "sceneflow/sim/random.hpp"
#include "sceneflow/sim/shapes.hpp"
#include "sceneflow/sim/world.hpp"

namespace sceneflow::sim::detail {

/// Body and cabin boxes plus four wheel cylinders.
std::vector<Shape> car_model(Random& rng, double length, double width);
/// Tall cargo box, low bonnet box, wheels.
std::vector<Shape> van_model(Random& rng, double length, double width);
/// Two wheels, frame, legs, leaning torso and head.
std::vector<Shape> cyclist_model(Random& rng);
/// Legs, arms, torso and head scaled to `height`.
std::vector<Shape> pedestrian_model(double height);
/// The swings of pedestrian_model's shapes (legs, torso, arms, head, in that order) for a walk at `speed_mps`:
/// legs about the hips and arms about the shoulders, in opposite phase, one gait cycle per stride of
/// 0.8 · height; `cycle_phase` (rad) sets where in its cycle the walk is at t = 0. `shapes` must be that model's
/// (possibly raised) shapes, whose tops are the joints.
std::vector<Swing> pedestrian_swings(const std::vector<Shape>& shapes, double height, double speed_mps,
                                     double cycle_phase);
/// Trunk cylinder and ellipsoid crown.
std::vector<Shape> tree_model(Random& rng);
/// A pole, sometimes with a lamp arm or a sign; `road_side` (+1/-1) is the
/// direction of local y in which the road lies.
std::vector<Shape> pole_model(Random& rng, double road_side);
/// A block of `length` (x) by `depth` (y) by `height`, sunk `sink` metres
/// into the ground, sometimes with a smaller top storey.
std::vector<Shape> building_model(Random& rng, double length, double depth, double height, double sink);
/// A vertical two-sided rectangle along x.
std::vector<Shape> wall_model(double length, double height, double sink);
/// A sidewalk slab: top `kerb_height` above the ground, `depth` below it.
std::vector<Shape> slab_model(double length, double width, double kerb_height, double depth);

}  // namespace sceneflow::sim::detail
