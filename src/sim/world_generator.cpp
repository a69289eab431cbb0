#include <algorithm>
#include <cmath>

#include "object_models.hpp"
#include "sceneflow/sim/random.hpp"
#include "sceneflow/sim/world.hpp"

namespace sceneflow::sim {

using Eigen::Vector2d;
using Eigen::Vector3d;

namespace {

constexpr double kPi = 3.14159265358979323846;

double draw(Random& rng, const Range& r) { return r.lo == r.hi ? r.lo : rng.uniform(r.lo, r.hi); }
std::int64_t draw(Random& rng, const CountRange& r) { return rng.integer(r.lo, r.hi); }

// Collision bookkeeping for placement: every footprint is a chain of circles
// along its heading, checked at times sampled over the scene's duration.
class Footprints {
 public:
  Footprints(double duration) {
    // Every 0.1 s, but never more than 200 checks per pair of footprints.
    const int steps = std::clamp(static_cast<int>(std::ceil(duration / 0.1)), 1, 200);
    for (int k = 0; k <= steps; ++k) times_.push_back(duration * k / steps);
  }

  bool fits(const Trajectory& tr, double length, double width, double margin) const {
    const Item candidate = make(tr, length, width, margin);
    for (const Item& other : items_) {
      if (collide(candidate, other)) return false;
    }
    return true;
  }
  void add(const Trajectory& tr, double length, double width, double margin) {
    items_.push_back(make(tr, length, width, margin));
  }

 private:
  struct Item {
    Trajectory tr;
    int circles;
    double spacing, radius;
  };
  Item make(const Trajectory& tr, double length, double width, double margin) const {
    const int n = std::max(1, static_cast<int>(std::ceil(length / std::max(width, 0.1))));
    const double spacing = length / n;
    const double radius = std::hypot(spacing / 2, width / 2) + margin;
    return {tr, n, spacing, radius};
  }
  static Vector2d centre(const Item& it, double t, int k) {
    const double yaw = it.tr.yaw_at(t);
    const double offset = (k - (it.circles - 1) / 2.0) * it.spacing;
    return it.tr.position_at(t) + offset * Vector2d(std::cos(yaw), std::sin(yaw));
  }
  bool collide(const Item& a, const Item& b) const {
    const bool static_pair = !a.tr.moving() && !b.tr.moving();
    for (double t : times_) {
      // Cheap reject on the bounding circles first.
      const double ra = a.circles * a.spacing / 2 + a.radius, rb = b.circles * b.spacing / 2 + b.radius;
      if ((a.tr.position_at(t) - b.tr.position_at(t)).norm() < ra + rb) {
        for (int i = 0; i < a.circles; ++i)
          for (int j = 0; j < b.circles; ++j)
            if ((centre(a, t, i) - centre(b, t, j)).norm() < a.radius + b.radius) return true;
      }
      if (static_pair) break;
    }
    return false;
  }
  std::vector<double> times_;
  std::vector<Item> items_;
};

struct Layout {
  double lanes_half = 0;  // |y| of the outer edge of the driving lanes
  double road_half = 0;   // kerb line
  int lanes = 1;
  double sidewalk[2] = {0, 0};  // per side (0: y < 0, 1: y > 0)
  double x_min = 0, x_max = 0;  // extent of the world
  double p_min = 0, p_max = 0;  // the populated stretch
};

int side_index(double side) { return side > 0 ? 1 : 0; }

class Builder {
 public:
  Builder(const WorldConfig& c, std::uint64_t seed) : c_(c), rng_(seed), footprints_(c.duration_s) {}

  World build() {
    terrain();
    layout();
    ground();
    ego();
    sidewalks();
    buildings();
    parked_cars();
    furniture();
    moving_cars();
    cyclists();
    pedestrians();
    return std::move(w_);
  }

 private:
  WorldObject& add(SemanticClass cls, bool upright, const Trajectory& tr, std::vector<Shape> shapes,
                   float reflectivity) {
    WorldObject o;
    o.id = next_id_++;
    o.semantic = cls;
    o.upright = upright;
    o.trajectory = tr;
    o.reflectivity = reflectivity;
    o.shapes = std::move(shapes);
    w_.objects.push_back(std::move(o));
    return w_.objects.back();
  }
  static Trajectory at(double x, double y, double yaw) {
    Trajectory t;
    t.start = Vector2d(x, y);
    t.yaw = yaw;
    return t;
  }
  // How far an upright footprint must sink so that no corner floats above the sloped terrain.
  double sink_for(double x, double length, double depth) const {
    const double gx = std::abs(w_.terrain.grade) + std::abs(w_.terrain.curvature) * (std::abs(x) + length);
    return 0.5 + gx * length / 2 + std::abs(w_.terrain.cross_slope) * depth / 2 + c_.bump_amplitude_m;
  }

  void terrain() {
    Terrain& t = w_.terrain;
    t.grade = draw(rng_, c_.grade);
    t.cross_slope = draw(rng_, c_.cross_slope);
    t.curvature = draw(rng_, c_.vertical_curvature);
    constexpr int kBumps = 4;
    for (int k = 0; k < kBumps; ++k) {
      const double wavelength = draw(rng_, c_.bump_wavelength_m);
      const double dir = rng_.uniform(0, 2 * kPi);
      Terrain::Bump b;
      b.kx = 2 * kPi / wavelength * std::cos(dir);
      b.ky = 2 * kPi / wavelength * std::sin(dir);
      b.phase = rng_.uniform(0, 2 * kPi);
      b.amplitude = c_.bump_amplitude_m / kBumps * rng_.uniform(0.5, 1.0);
      t.bumps.push_back(b);
    }
  }

  void layout() {
    l_.lanes = static_cast<int>(draw(rng_, c_.lanes_per_direction));
    l_.lanes_half = l_.lanes * c_.lane_width_m;
    l_.road_half = l_.lanes_half + c_.parking_lane_width_m;
    l_.sidewalk[0] = draw(rng_, c_.sidewalk_width_m);
    l_.sidewalk[1] = draw(rng_, c_.sidewalk_width_m);
    l_.x_min = -c_.extent_behind_m;
    l_.x_max = c_.extent_ahead_m;
    l_.p_min = -c_.populated_behind_m;
    l_.p_max = c_.populated_ahead_m;
    w_.road_half_width = l_.road_half;
  }

  void ground() {
    const double cell = c_.ground_cell_m;
    const int nx = std::max(1, static_cast<int>(std::ceil((l_.x_max - l_.x_min) / cell)));
    const int ny = std::max(1, static_cast<int>(std::ceil(2 * c_.extent_side_m / cell)));
    const double y0 = -c_.extent_side_m;
    std::vector<double> h(static_cast<std::size_t>(nx + 1) * (ny + 1));
    for (int j = 0; j <= ny; ++j)
      for (int i = 0; i <= nx; ++i)
        h[static_cast<std::size_t>(j) * (nx + 1) + i] = w_.terrain.height(l_.x_min + i * cell, y0 + j * cell);
    w_.ground = std::make_shared<HeightField>(l_.x_min, y0, cell, nx, ny, std::move(h));
  }

  void ego() {
    Trajectory& e = w_.ego;
    const int lane = static_cast<int>(rng_.integer(0, l_.lanes - 1));
    e.start = Vector2d(0.0, -(lane + 0.5) * c_.lane_width_m + rng_.uniform(-0.3, 0.3));
    e.yaw = rng_.uniform(-0.02, 0.02);
    e.speed = draw(rng_, c_.ego_speed_mps);
    e.yaw_rate = rng_.uniform(-c_.ego_yaw_rate_max, c_.ego_yaw_rate_max);
    footprints_.add(e, 4.6, 1.9, 0.3);
  }

  void sidewalks() {
    const double kerb = draw(rng_, c_.kerb_height_m);
    kerb_ = kerb;
    constexpr double kSegment = 10.0;  // short slabs follow the terrain's curvature
    for (double side : {-1.0, 1.0}) {
      const double width = l_.sidewalk[side_index(side)];
      const double y = side * (l_.road_half + width / 2);
      for (double x = l_.x_min; x < l_.x_max; x += kSegment) {
        const double len = std::min(kSegment, l_.x_max - x);
        WorldObject& o = add(SemanticClass::kSidewalk, false, at(x + len / 2, y, 0.0),
                             detail::slab_model(len, width, kerb, 0.3), 0.35f);
        o.ground = true;
      }
    }
  }

  void buildings() {
    for (double side : {-1.0, 1.0}) {
      const double front = l_.road_half + l_.sidewalk[side_index(side)];
      double x = l_.x_min;
      while (x < l_.x_max) {
        if (rng_.bernoulli(c_.building_gap_probability)) {
          const double gap = rng_.uniform(3.0, 12.0);
          if (rng_.bernoulli(c_.wall_probability)) {
            const double height = rng_.uniform(0.8, 2.5);
            const double y = side * (front + rng_.uniform(0.2, 1.5));
            const double sink = sink_for(x, gap, 0.0);
            add(SemanticClass::kWall, true, at(x + gap / 2, y, 0.0), detail::wall_model(gap, height, sink),
                static_cast<float>(rng_.uniform(0.2, 0.6)));
          }
          x += gap;
          continue;
        }
        const double length = draw(rng_, c_.building_length_m);
        const double depth = draw(rng_, c_.building_depth_m);
        const double height = draw(rng_, c_.building_height_m);
        const double setback = draw(rng_, c_.building_setback_m);
        const double y = side * (front + setback + depth / 2);
        const double sink = sink_for(x, length, depth);
        add(SemanticClass::kBuilding, true, at(x + length / 2, y, rng_.uniform(-0.03, 0.03)),
            detail::building_model(rng_, length, depth, height, sink), static_cast<float>(rng_.uniform(0.2, 0.7)));
        x += length + rng_.uniform(0.0, 1.5);
      }
    }
  }

  std::pair<SemanticClass, std::vector<Shape>> vehicle(double& length, double& width) {
    if (rng_.bernoulli(c_.van_fraction)) {
      length = draw(rng_, c_.van_length_m);
      width = rng_.uniform(1.9, 2.1);
      return {SemanticClass::kVan, detail::van_model(rng_, length, width)};
    }
    length = draw(rng_, c_.car_length_m);
    width = rng_.uniform(1.6, 1.95);
    return {SemanticClass::kCar, detail::car_model(rng_, length, width)};
  }

  void parked_cars() {
    if (c_.parking_lane_width_m <= 0) return;
    const std::int64_t n = draw(rng_, c_.parked_cars);
    for (std::int64_t k = 0; k < n; ++k) {
      double length = 0, width = 0;
      auto [cls, shapes] = vehicle(length, width);
      for (int attempt = 0; attempt < 20; ++attempt) {
        const double side = rng_.bernoulli(0.5) ? 1.0 : -1.0;
        const double y = side * (l_.lanes_half + c_.parking_lane_width_m / 2) + rng_.uniform(-0.15, 0.15);
        const double yaw = (rng_.bernoulli(0.5) ? 0.0 : kPi) + rng_.uniform(-0.05, 0.05);
        const Trajectory tr = at(rng_.uniform(l_.p_min, l_.p_max), y, yaw);
        if (!footprints_.fits(tr, length, width, 0.3)) continue;
        footprints_.add(tr, length, width, 0.3);
        add(cls, false, tr, std::move(shapes), static_cast<float>(rng_.uniform(0.05, 0.9)));
        break;
      }
    }
  }

  void furniture() {
    const std::int64_t poles = draw(rng_, c_.poles);
    for (std::int64_t k = 0; k < poles; ++k) {
      for (int attempt = 0; attempt < 20; ++attempt) {
        const double side = rng_.bernoulli(0.5) ? 1.0 : -1.0;
        const Trajectory tr = at(rng_.uniform(l_.p_min, l_.p_max), side * (l_.road_half + rng_.uniform(0.3, 0.7)), 0.0);
        if (!footprints_.fits(tr, 0.3, 0.3, 0.2)) continue;
        footprints_.add(tr, 0.3, 0.3, 0.2);
        add(SemanticClass::kPole, true, tr, detail::pole_model(rng_, -side), static_cast<float>(rng_.uniform(0.3, 0.8)));
        break;
      }
    }
    const std::int64_t trees = draw(rng_, c_.trees);
    for (std::int64_t k = 0; k < trees; ++k) {
      for (int attempt = 0; attempt < 20; ++attempt) {
        const double side = rng_.bernoulli(0.5) ? 1.0 : -1.0;
        const double walk = l_.sidewalk[side_index(side)];
        const double y = side * (l_.road_half + std::max(0.4, walk - rng_.uniform(0.5, 1.0)));
        const Trajectory tr = at(rng_.uniform(l_.p_min, l_.p_max), y, rng_.uniform(0, 2 * kPi));
        if (!footprints_.fits(tr, 0.6, 0.6, 0.3)) continue;
        footprints_.add(tr, 0.6, 0.6, 0.3);
        add(SemanticClass::kVegetation, true, tr, detail::tree_model(rng_), static_cast<float>(rng_.uniform(0.3, 0.6)));
        break;
      }
    }
  }

  bool maybe_stopped(Trajectory& tr, const Range& speed) {
    if (rng_.bernoulli(c_.stopped_fraction)) {
      tr.speed = 0;
      tr.yaw_rate = 0;
      return true;
    }
    tr.speed = draw(rng_, speed);
    tr.yaw_rate = rng_.uniform(-c_.agent_yaw_rate_max, c_.agent_yaw_rate_max);
    return false;
  }

  void moving_cars() {
    const std::int64_t n = draw(rng_, c_.moving_cars);
    for (std::int64_t k = 0; k < n; ++k) {
      double length = 0, width = 0;
      auto [cls, shapes] = vehicle(length, width);
      for (int attempt = 0; attempt < 20; ++attempt) {
        const int lane = static_cast<int>(rng_.integer(0, 2 * l_.lanes - 1));
        const bool forward = lane < l_.lanes;  // y < 0 lanes drive towards +x
        const int in_dir = forward ? lane : lane - l_.lanes;
        const double y = (forward ? -1.0 : 1.0) * (in_dir + 0.5) * c_.lane_width_m + rng_.uniform(-0.3, 0.3);
        Trajectory tr = at(rng_.uniform(l_.p_min, l_.p_max), y,
                           (forward ? 0.0 : kPi) + rng_.uniform(-0.03, 0.03));
        maybe_stopped(tr, c_.car_speed_mps);
        if (!footprints_.fits(tr, length, width, 0.4)) continue;
        footprints_.add(tr, length, width, 0.4);
        add(cls, false, tr, std::move(shapes), static_cast<float>(rng_.uniform(0.05, 0.9)));
        break;
      }
    }
  }

  void cyclists() {
    const std::int64_t n = draw(rng_, c_.cyclists);
    for (std::int64_t k = 0; k < n; ++k) {
      for (int attempt = 0; attempt < 20; ++attempt) {
        const bool forward = rng_.bernoulli(0.5);
        const double y = (forward ? -1.0 : 1.0) * (l_.lanes_half - 0.8) + rng_.uniform(-0.3, 0.3);
        Trajectory tr = at(rng_.uniform(l_.p_min, l_.p_max), y,
                           (forward ? 0.0 : kPi) + rng_.uniform(-0.05, 0.05));
        maybe_stopped(tr, c_.cyclist_speed_mps);
        if (!footprints_.fits(tr, 1.8, 0.6, 0.3)) continue;
        footprints_.add(tr, 1.8, 0.6, 0.3);
        add(SemanticClass::kCyclist, false, tr, detail::cyclist_model(rng_), static_cast<float>(rng_.uniform(0.2, 0.7)));
        break;
      }
    }
  }

  void pedestrians() {
    const std::int64_t n = draw(rng_, c_.pedestrians);
    for (std::int64_t k = 0; k < n; ++k) {
      const double height = rng_.uniform(1.5, 1.95);
      for (int attempt = 0; attempt < 20; ++attempt) {
        Trajectory tr;
        const bool on_sidewalk = rng_.bernoulli(0.85);
        if (on_sidewalk) {  // walking along a sidewalk
          const double side = rng_.bernoulli(0.5) ? 1.0 : -1.0;
          const double walk = l_.sidewalk[side_index(side)];
          const double y = side * (l_.road_half + rng_.uniform(0.3, std::max(0.31, walk - 0.3)));
          tr = at(rng_.uniform(l_.p_min, l_.p_max), y, (rng_.bernoulli(0.5) ? 0.0 : kPi) + rng_.uniform(-0.25, 0.25));
        } else {  // crossing the road
          tr = at(rng_.uniform(l_.p_min, l_.p_max), rng_.uniform(-l_.road_half, l_.road_half),
                  (rng_.bernoulli(0.5) ? 0.5 : -0.5) * kPi + rng_.uniform(-0.2, 0.2));
        }
        maybe_stopped(tr, c_.pedestrian_speed_mps);
        tr.yaw_rate *= 0.5;
        if (!footprints_.fits(tr, 0.5, 0.6, 0.2)) continue;
        footprints_.add(tr, 0.5, 0.6, 0.2);
        std::vector<Shape> body = detail::pedestrian_model(height);
        if (on_sidewalk) {  // standing on the slab, not on the terrain under it
          for (Shape& shape : body) shape.pose.translation().z() += kerb_;
        }
        WorldObject& person =
            add(SemanticClass::kPedestrian, false, tr, std::move(body), static_cast<float>(rng_.uniform(0.2, 0.6)));
        if (c_.articulated_pedestrians && tr.moving()) {
          // The gait's phase comes from the id, not from the generator's draws, so that a world is the same with
          // and without articulation but for the limbs.
          const double phase = 2.399963229728653 * person.id;  // golden angle steps
          person.swings = detail::pedestrian_swings(person.shapes, height, tr.speed, phase);
        }
        break;
      }
    }
  }

  const WorldConfig& c_;
  Random rng_;
  Footprints footprints_;
  Layout l_;
  World w_;
  std::int32_t next_id_ = 1;
  double kerb_ = 0.0;
};

}  // namespace

World generate_world(const WorldConfig& config, std::uint64_t seed) {
  config.validate();
  return Builder(config, seed).build();
}

}  // namespace sceneflow::sim
