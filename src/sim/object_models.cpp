#include "object_models.hpp"

#include <cmath>

namespace sceneflow::sim::detail {

using Eigen::Isometry3d;
using Eigen::Vector3d;

namespace {
constexpr double kPi = 3.14159265358979323846;

Isometry3d at(double x, double y, double z) {
  Isometry3d p = Isometry3d::Identity();
  p.translation() = Vector3d(x, y, z);
  return p;
}
Isometry3d at(double x, double y, double z, const Eigen::Matrix3d& r) {
  Isometry3d p = at(x, y, z);
  p.linear() = r;
  return p;
}
Eigen::Matrix3d rot_x(double a) { return Eigen::AngleAxisd(a, Vector3d::UnitX()).toRotationMatrix(); }
Eigen::Matrix3d rot_y(double a) { return Eigen::AngleAxisd(a, Vector3d::UnitY()).toRotationMatrix(); }

void add_wheels(std::vector<Shape>& shapes, double length, double width, double radius, double inset) {
  const double half_w = 0.11;
  for (double sx : {-1.0, 1.0}) {
    for (double sy : {-1.0, 1.0}) {
      // Cylinder axis (local z) turned onto y.
      shapes.push_back(Shape::cylinder(
          radius, half_w, at(sx * (length / 2 - radius - inset), sy * (width / 2 - half_w), radius, rot_x(kPi / 2))));
    }
  }
}
}  // namespace

std::vector<Shape> car_model(Random& rng, double length, double width) {
  std::vector<Shape> s;
  const double clearance = rng.uniform(0.18, 0.25);
  const double body_h = rng.uniform(0.55, 0.75);
  s.push_back(Shape::box(Vector3d(length / 2, width / 2, body_h / 2), at(0, 0, clearance + body_h / 2)));
  const double cabin_len = length * rng.uniform(0.42, 0.55);
  const double cabin_h = rng.uniform(0.40, 0.55);
  const double cabin_x = -length * rng.uniform(0.02, 0.10);
  s.push_back(Shape::box(Vector3d(cabin_len / 2, width * 0.44, cabin_h / 2),
                         at(cabin_x, 0, clearance + body_h + cabin_h / 2)));
  add_wheels(s, length, width, rng.uniform(0.30, 0.36), rng.uniform(0.3, 0.5));
  return s;
}

std::vector<Shape> van_model(Random& rng, double length, double width) {
  std::vector<Shape> s;
  const double clearance = rng.uniform(0.22, 0.3);
  const double height = rng.uniform(1.9, 2.5);
  const double bonnet = rng.uniform(0.9, 1.3);
  const double cargo_len = length - bonnet;
  s.push_back(Shape::box(Vector3d(cargo_len / 2, width / 2, (height - clearance) / 2),
                         at(-length / 2 + cargo_len / 2, 0, clearance + (height - clearance) / 2)));
  const double bonnet_h = rng.uniform(0.75, 0.95);
  s.push_back(Shape::box(Vector3d(bonnet / 2 + 0.1, width * 0.48, bonnet_h / 2),
                         at(length / 2 - bonnet / 2 - 0.1, 0, clearance + bonnet_h / 2)));
  add_wheels(s, length, width, rng.uniform(0.33, 0.4), rng.uniform(0.25, 0.45));
  return s;
}

std::vector<Shape> cyclist_model(Random& rng) {
  std::vector<Shape> s;
  const double r = rng.uniform(0.32, 0.36);
  for (double sx : {-1.0, 1.0}) s.push_back(Shape::cylinder(r, 0.02, at(sx * 0.52, 0, r, rot_x(kPi / 2))));
  s.push_back(Shape::box(Vector3d(0.45, 0.03, 0.1), at(0, 0, 0.6)));
  s.push_back(Shape::cylinder(0.07, 0.26, at(-0.05, 0.12, 0.68)));
  s.push_back(Shape::cylinder(0.07, 0.26, at(-0.05, -0.12, 0.68)));
  const double lean = rng.uniform(0.3, 0.7);
  s.push_back(Shape::box(Vector3d(0.12, 0.19, 0.3), at(0.0, 0, 1.2, rot_y(lean))));
  s.push_back(Shape::ellipsoid(Vector3d(0.11, 0.1, 0.12), at(0.22, 0, 1.55)));
  return s;
}

std::vector<Shape> pedestrian_model(double height) {
  const double k = height / 1.75;
  std::vector<Shape> s;
  const double leg_hh = 0.23 * height;
  for (double sy : {-1.0, 1.0}) s.push_back(Shape::cylinder(0.075 * k, leg_hh, at(0, sy * 0.1 * k, leg_hh)));
  const double torso_c = 2 * leg_hh + 0.17 * height;
  s.push_back(Shape::ellipsoid(Vector3d(0.13 * k, 0.21 * k, 0.18 * height), at(0, 0, torso_c)));
  for (double sy : {-1.0, 1.0}) {
    s.push_back(Shape::cylinder(0.045 * k, 0.16 * height, at(0, sy * 0.26 * k, torso_c - 0.02 * height)));
  }
  s.push_back(Shape::ellipsoid(Vector3d(0.1, 0.085, 0.115) * k, at(0, 0, height - 0.115 * k)));
  return s;
}

std::vector<Swing> pedestrian_swings(const std::vector<Shape>& shapes, double height, double speed_mps,
                                     double cycle_phase) {
  std::vector<Swing> swings(shapes.size());
  const double frequency = std::abs(speed_mps) / (0.8 * height);
  // The joint at the top of a limb (a cylinder along its z axis).
  const auto joint = [&](std::size_t k) {
    return Vector3d(shapes[k].pose.translation() + shapes[k].pose.linear() * Vector3d(0, 0, shapes[k].size.z()));
  };
  for (std::size_t k : {std::size_t{0}, std::size_t{1}, std::size_t{3}, std::size_t{4}}) {
    const bool leg = k < 2;
    const bool left = k == 1 || k == 4;
    Swing& s = swings[k];
    s.pivot = joint(k);
    s.axis = Vector3d::UnitY();
    s.amplitude = leg ? 0.4 : 0.3;  // rad: about 23 and 17 degrees either way
    s.frequency = frequency;
    // The legs swing in opposite phase, and each arm against the leg on its side.
    s.phase = cycle_phase + (left ? kPi : 0.0) + (leg ? 0.0 : kPi);
  }
  return swings;
}

std::vector<Shape> tree_model(Random& rng) {
  std::vector<Shape> s;
  const double trunk_r = rng.uniform(0.1, 0.3);
  const double trunk_h = rng.uniform(1.8, 3.5);
  const double a = rng.uniform(1.2, 3.0);
  const double c = rng.uniform(1.5, 3.5);
  s.push_back(Shape::cylinder(trunk_r, (trunk_h + 0.5 * c) / 2, at(0, 0, (trunk_h + 0.5 * c) / 2 - 0.2)));
  s.push_back(Shape::ellipsoid(Vector3d(a, a * rng.uniform(0.8, 1.2), c), at(0, 0, trunk_h + 0.8 * c)));
  return s;
}

std::vector<Shape> pole_model(Random& rng, double road_side) {
  std::vector<Shape> s;
  const double r = rng.uniform(0.06, 0.15);
  const double h = rng.uniform(3.5, 9.0);
  s.push_back(Shape::cylinder(r, h / 2 + 0.1, at(0, 0, h / 2 - 0.1)));
  const double kind = rng.uniform();
  if (kind < 0.35) {  // street lamp: an arm reaching over the road
    const double arm = rng.uniform(1.0, 2.5);
    s.push_back(Shape::box(Vector3d(0.08, arm / 2, 0.06), at(0, road_side * arm / 2, h - 0.1)));
    s.push_back(Shape::box(Vector3d(0.25, 0.12, 0.06), at(0, road_side * arm, h - 0.2)));
  } else if (kind < 0.65) {  // traffic sign facing the traffic
    const double half = rng.uniform(0.3, 0.45);
    s.push_back(Shape::rectangle(half, half, at(0, 0, std::min(h, 2.8) - half, rot_y(kPi / 2))));
  }
  return s;
}

std::vector<Shape> building_model(Random& rng, double length, double depth, double height, double sink) {
  std::vector<Shape> s;
  s.push_back(Shape::box(Vector3d(length / 2, depth / 2, (height + sink) / 2), at(0, 0, (height - sink) / 2)));
  if (rng.bernoulli(0.35) && height > 6) {
    const double top = rng.uniform(2.5, 4.0);
    const double l = length * rng.uniform(0.5, 0.9);
    const double d = depth * rng.uniform(0.5, 0.8);
    s.push_back(Shape::box(Vector3d(l / 2, d / 2, top / 2 + 0.05), at(0, 0, height + top / 2)));
  }
  if (rng.bernoulli(0.4)) {  // a ground-floor porch or shop front protruding from the façade
    const double w = std::min(length * 0.4, rng.uniform(2.0, 6.0));
    const double h = rng.uniform(2.5, 3.5);
    const double x = rng.uniform(-length / 2 + w / 2, length / 2 - w / 2);
    for (double side : {-1.0, 1.0}) {
      s.push_back(Shape::box(Vector3d(w / 2, 0.6, (h + sink) / 2), at(x, side * depth / 2, (h - sink) / 2)));
    }
  }
  return s;
}

std::vector<Shape> wall_model(double length, double height, double sink) {
  // The rectangle's z = 0 plane turned to face +-y; local y becomes height.
  return {Shape::rectangle(length / 2, (height + sink) / 2, at(0, 0, (height - sink) / 2, rot_x(kPi / 2)))};
}

std::vector<Shape> slab_model(double length, double width, double kerb_height, double depth) {
  return {Shape::box(Vector3d(length / 2, width / 2, (kerb_height + depth) / 2), at(0, 0, (kerb_height - depth) / 2))};
}

}  // namespace sceneflow::sim::detail
