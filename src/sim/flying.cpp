#include "sceneflow/sim/flying.hpp"

#include <ATen/Parallel.h>

#include <algorithm>
#include <cmath>
#include <fmt/core.h>
#include <nlohmann/json.hpp>

#include "json_fields.hpp"
#include "sceneflow/sim/random.hpp"
#include "sceneflow/sim/ray_caster.hpp"
#include "sceneflow/sim/world.hpp"

namespace sceneflow::sim {

using Eigen::Isometry3d;
using Eigen::Vector3d;

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

std::string to_string(FlyingSampling s) { return s == FlyingSampling::kDepth ? "depth" : "surface"; }

double draw(Random& rng, const Range& r) { return r.lo == r.hi ? r.lo : rng.uniform(r.lo, r.hi); }

Vector3d random_unit(Random& rng) {
  const double z = rng.uniform(-1.0, 1.0);
  const double a = rng.uniform(0.0, 2 * kPi);
  const double s = std::sqrt(std::max(0.0, 1 - z * z));
  return Vector3d(s * std::cos(a), s * std::sin(a), z);
}

Eigen::Matrix3d random_rotation(Random& rng, double max_angle_rad) {
  return Eigen::AngleAxisd(rng.uniform(0.0, max_angle_rad), random_unit(rng)).toRotationMatrix();
}

struct FlyingObject {
  std::int32_t id = 0;
  SemanticClass semantic = SemanticClass::kFlyingObject;
  std::vector<Shape> shapes;  // object frame
  Isometry3d pose1 = Isometry3d::Identity();
  Isometry3d motion = Isometry3d::Identity();  // world-frame: pose2 = motion * pose1
  Vector3d albedo = Vector3d::Ones();
  double checker = 0.3;  // texture cell (m)
};

struct Camera {
  double width, height, focal;
  // Unit ray through image position (u right, v down), in the camera frame (x forward, y left, z up).
  Vector3d ray(double u, double v) const {
    return Vector3d(focal, -(u - width / 2), -(v - height / 2)).normalized();
  }
  bool project(const Vector3d& p, double& u, double& v) const {
    if (!(p.x() > 1e-6)) return false;
    u = width / 2 - focal * p.y() / p.x();
    v = height / 2 - focal * p.z() / p.x();
    return u >= 0 && u < width && v >= 0 && v < height;
  }
};

// A rotation r about `centre` followed by a translation t.
Isometry3d motion_about(const Vector3d& centre, const Eigen::Matrix3d& r, const Vector3d& t) {
  Isometry3d m = Isometry3d::Identity();
  m.linear() = r;
  m.translation() = centre - r * centre + t;
  return m;
}

Shape random_primitive(Random& rng, double size) {
  const double k = rng.uniform();
  const Vector3d dims(size * rng.uniform(0.25, 0.5), size * rng.uniform(0.25, 0.5), size * rng.uniform(0.25, 0.5));
  Isometry3d pose = Isometry3d::Identity();
  if (k < 0.4) return Shape::box(dims, pose);
  if (k < 0.65) return Shape::cylinder(dims.x(), dims.z(), pose);
  if (k < 0.9) return Shape::ellipsoid(dims, pose);
  return Shape::rectangle(dims.x() * 1.5, dims.y() * 1.5, pose);
}

std::vector<FlyingObject> build_scene(const FlyingConfig& c, Random& rng, const Camera& cam, Isometry3d& camera_motion) {
  std::vector<FlyingObject> objects;
  std::int32_t next_id = 1;
  const double half_fov_h = std::atan(cam.width / 2 / cam.focal);
  const double half_fov_v = std::atan(cam.height / 2 / cam.focal);

  // Backdrop: a large plane facing the camera, tilted, covering the view.
  {
    FlyingObject o;
    o.id = next_id++;
    o.semantic = SemanticClass::kBackground;
    const double depth = draw(rng, c.background_depth_m);
    const double half_y = depth * std::tan(half_fov_h) * 1.8 + 3.0;
    const double half_z = depth * std::tan(half_fov_v) * 1.8 + 3.0;
    // A rectangle's normal is its local z; turn it onto -x (facing the camera), then tilt.
    Eigen::Matrix3d face = Eigen::AngleAxisd(-kPi / 2, Vector3d::UnitY()).toRotationMatrix();
    const Eigen::Matrix3d tilt = (Eigen::AngleAxisd(rng.uniform(-0.4, 0.4), Vector3d::UnitZ()) *
                                  Eigen::AngleAxisd(rng.uniform(-0.3, 0.3), Vector3d::UnitY()))
                                     .toRotationMatrix();
    o.shapes.push_back(Shape::rectangle(half_z, half_y, Isometry3d::Identity()));
    o.pose1.linear() = tilt * face;
    o.pose1.translation() = Vector3d(depth, 0, 0);
    o.albedo = Vector3d(rng.uniform(0.2, 0.9), rng.uniform(0.2, 0.9), rng.uniform(0.2, 0.9));
    o.checker = rng.uniform(0.5, 2.0);
    o.motion = motion_about(o.pose1.translation(), random_rotation(rng, 0.1 * c.max_rotation_deg * kDeg),
                            0.3 * c.max_translation_m * rng.uniform() * random_unit(rng));
    objects.push_back(o);
  }
  auto place_in_view = [&](double depth) {
    const double u = rng.uniform(0.0, cam.width), v = rng.uniform(0.0, cam.height);
    const Vector3d r = cam.ray(u, v);
    return Vector3d(r / r.x() * depth);
  };
  const std::int64_t background = rng.integer(c.background_objects.lo, c.background_objects.hi);
  for (std::int64_t k = 0; k < background; ++k) {
    FlyingObject o;
    o.id = next_id++;
    o.semantic = SemanticClass::kBackground;
    const double size = rng.uniform(4.0, 10.0);
    o.shapes.push_back(Shape::box(Vector3d(size * rng.uniform(0.2, 0.6), size * rng.uniform(0.2, 0.6),
                                           size * rng.uniform(0.2, 0.6)),
                                  Isometry3d::Identity()));
    o.pose1.linear() = random_rotation(rng, kPi);
    o.pose1.translation() = place_in_view(rng.uniform(0.6, 0.95) * c.background_depth_m.lo);
    o.albedo = Vector3d(rng.uniform(0.1, 1.0), rng.uniform(0.1, 1.0), rng.uniform(0.1, 1.0));
    o.checker = rng.uniform(0.3, 1.5);
    o.motion = motion_about(o.pose1.translation(), random_rotation(rng, 0.5 * c.max_rotation_deg * kDeg),
                            0.5 * c.max_translation_m * rng.uniform() * random_unit(rng));
    objects.push_back(o);
  }
  const std::int64_t count = rng.integer(c.objects.lo, c.objects.hi);
  for (std::int64_t k = 0; k < count; ++k) {
    FlyingObject o;
    o.id = next_id++;
    const double size = draw(rng, c.object_size_m);
    const int parts = rng.bernoulli(c.composite_fraction) ? static_cast<int>(rng.integer(2, 4)) : 1;
    for (int p = 0; p < parts; ++p) {
      Shape s = random_primitive(rng, size);
      s.pose.linear() = random_rotation(rng, kPi);
      if (parts > 1) s.pose.translation() = 0.35 * size * random_unit(rng);
      o.shapes.push_back(s);
    }
    o.pose1.linear() = random_rotation(rng, kPi);
    o.pose1.translation() = place_in_view(draw(rng, c.object_depth_m));
    o.albedo = Vector3d(rng.uniform(0.1, 1.0), rng.uniform(0.1, 1.0), rng.uniform(0.1, 1.0));
    o.checker = rng.uniform(0.05, 0.4);
    const Eigen::Matrix3d r = random_rotation(rng, c.max_rotation_deg * kDeg);
    o.motion = motion_about(o.pose1.translation(), r, c.max_translation_m * std::cbrt(rng.uniform()) * random_unit(rng));
    objects.push_back(o);
  }
  camera_motion.linear() = random_rotation(rng, c.camera_max_rotation_deg * kDeg);
  camera_motion.translation() = c.camera_max_translation_m * std::cbrt(rng.uniform()) * random_unit(rng);
  return objects;
}

RayCaster snapshot(const std::vector<FlyingObject>& objects, bool second) {
  std::vector<PosedShape> posed;
  for (std::size_t i = 0; i < objects.size(); ++i) {
    const Isometry3d pose = second ? objects[i].motion * objects[i].pose1 : objects[i].pose1;
    for (const Shape& s : objects[i].shapes) posed.push_back({s, pose * s.pose, static_cast<std::int32_t>(i)});
  }
  return RayCaster(std::move(posed), nullptr, 2.0);
}

// Albedo modulated by a 3D checker in the shape's own frame, so that a
// surface point keeps its colour as the object moves.
Vector3d surface_colour(const FlyingObject& o, const PosedShape& shape, const Vector3d& world_point) {
  const Vector3d local = shape.world_from_shape.inverse() * world_point;
  const long parity = static_cast<long>(std::floor(local.x() / o.checker)) +
                      static_cast<long>(std::floor(local.y() / o.checker)) +
                      static_cast<long>(std::floor(local.z() / o.checker));
  return o.albedo * ((parity & 1) ? 0.6 : 1.0);
}

struct Sample {
  Vector3d world;  // frame-1 world (= camera-1) coordinates, or frame-2 world for frame 2
  std::int32_t object = -1;
  std::int32_t shape = -1;
};

// Depth-image samples: random continuous pixel positions, first hits within max depth.
std::vector<Sample> depth_samples(const FlyingConfig& c, const Camera& cam, const RayCaster& scene,
                                  const Isometry3d& world_from_camera, std::uint64_t seed) {
  std::vector<Sample> out;
  const Vector3d origin = world_from_camera.translation();
  for (int batch = 0; batch < 16 && static_cast<int>(out.size()) < c.points; ++batch) {
    const std::int64_t rays = static_cast<std::int64_t>(c.points) * 5 / 4 + 64;
    std::vector<Sample> found(static_cast<std::size_t>(rays));
    at::parallel_for(0, rays, 512, [&](std::int64_t b, std::int64_t e) {
      for (std::int64_t k = b; k < e; ++k) {
        Random rng(combine_seed(combine_seed(seed, static_cast<std::uint64_t>(batch)), static_cast<std::uint64_t>(k)));
        const Vector3d local = cam.ray(rng.uniform(0.0, cam.width), rng.uniform(0.0, cam.height));
        const Vector3d dir = world_from_camera.linear() * local;
        // Depth is x in the camera frame: range = depth / local.x.
        const auto hit = scene.cast(origin, dir, 1e-6, c.max_depth_m / local.x());
        if (!hit) continue;
        found[static_cast<std::size_t>(k)] = Sample{origin + hit->t * dir, hit->object, hit->shape};
      }
    });
    for (const Sample& s : found) {
      if (s.object >= 0 && static_cast<int>(out.size()) < c.points) out.push_back(s);
    }
  }
  return out;
}

void sample_on_shape(Random& rng, const Shape& s, Vector3d& p) {
  const Vector3d& z = s.size;
  switch (s.kind) {
    case ShapeKind::kBox: {
      const double areas[3] = {z.y() * z.z(), z.x() * z.z(), z.x() * z.y()};  // faces normal to x, y, z
      double pick = rng.uniform(0.0, areas[0] + areas[1] + areas[2]);
      int axis = pick < areas[0] ? 0 : (pick < areas[0] + areas[1] ? 1 : 2);
      p = Vector3d(rng.uniform(-z.x(), z.x()), rng.uniform(-z.y(), z.y()), rng.uniform(-z.z(), z.z()));
      p[axis] = rng.bernoulli(0.5) ? z[axis] : -z[axis];
      return;
    }
    case ShapeKind::kCylinder: {
      const double side = 2 * z.x() * 2 * z.z(), caps = 2 * z.x() * z.x() * 0.5 * 2;
      const double a = rng.uniform(0.0, 2 * kPi);
      if (rng.uniform(0.0, side + caps) < side) {
        p = Vector3d(z.x() * std::cos(a), z.x() * std::sin(a), rng.uniform(-z.z(), z.z()));
      } else {
        const double r = z.x() * std::sqrt(rng.uniform());
        p = Vector3d(r * std::cos(a), r * std::sin(a), rng.bernoulli(0.5) ? z.z() : -z.z());
      }
      return;
    }
    case ShapeKind::kEllipsoid:
      p = random_unit(rng).cwiseProduct(z);  // not exactly area-uniform on elongated ellipsoids
      return;
    case ShapeKind::kRectangle:
      p = Vector3d(rng.uniform(-z.x(), z.x()), rng.uniform(-z.y(), z.y()), 0.0);
      return;
  }
}

// Surface samples: area-weighted over all shapes, kept when inside the camera's view and depth.
std::vector<Sample> surface_samples(const FlyingConfig& c, const Camera& cam, const RayCaster& scene,
                                    const Isometry3d& world_from_camera, std::uint64_t seed) {
  const auto& shapes = scene.shapes();
  std::vector<double> cumulative;
  double total = 0;
  for (const PosedShape& s : shapes) {
    // Only the part of the backdrop near the view matters; cap its weight.
    total += std::min(shape_area(s.shape), 400.0);
    cumulative.push_back(total);
  }
  std::vector<Sample> out;
  Random rng(seed);
  const Isometry3d camera_from_world = world_from_camera.inverse();
  for (std::int64_t tries = 0; tries < static_cast<std::int64_t>(c.points) * 200 && static_cast<int>(out.size()) < c.points;
       ++tries) {
    const double pick = rng.uniform(0.0, total);
    const std::size_t k = static_cast<std::size_t>(std::lower_bound(cumulative.begin(), cumulative.end(), pick) -
                                                   cumulative.begin());
    const PosedShape& s = shapes[std::min(k, shapes.size() - 1)];
    Vector3d local = Vector3d::Zero();
    sample_on_shape(rng, s.shape, local);
    const Vector3d w = s.world_from_shape * local;
    const Vector3d p = camera_from_world * w;
    double u, v;
    if (!cam.project(p, u, v) || p.x() > c.max_depth_m) continue;
    out.push_back(Sample{w, s.object, static_cast<std::int32_t>(std::min(k, shapes.size() - 1))});
  }
  return out;
}

}  // namespace

void FlyingConfig::apply_json(const nlohmann::json& json, const std::string& prefix) {
  detail::JsonFields f(json, prefix);
  f.read("points", points);
  std::string mode = to_string(sampling);
  f.read("sampling", mode);
  if (mode == "depth") {
    sampling = FlyingSampling::kDepth;
  } else if (mode == "surface") {
    sampling = FlyingSampling::kSurface;
  } else {
    throw core::ConfigError(prefix + "sampling", "expected depth or surface, got '" + mode + "'");
  }
  f.read("image_width", image_width);
  f.read("image_height", image_height);
  f.read("focal_px", focal_px);
  f.read("max_depth_m", max_depth_m);
  f.read("objects", objects);
  f.read("composite_fraction", composite_fraction);
  f.read("object_size_m", object_size_m);
  f.read("object_depth_m", object_depth_m);
  f.read("background_objects", background_objects);
  f.read("background_depth_m", background_depth_m);
  f.read("max_rotation_deg", max_rotation_deg);
  f.read("max_translation_m", max_translation_m);
  f.read("camera_max_rotation_deg", camera_max_rotation_deg);
  f.read("camera_max_translation_m", camera_max_translation_m);
  f.finish();
  validate(prefix);
}

FlyingConfig FlyingConfig::from_json(const nlohmann::json& json, const std::string& prefix) {
  FlyingConfig c;
  c.apply_json(json, prefix);
  return c;
}

nlohmann::json FlyingConfig::to_json() const {
  nlohmann::json j;
  j["points"] = points;
  j["sampling"] = to_string(sampling);
  j["image_width"] = image_width;
  j["image_height"] = image_height;
  j["focal_px"] = focal_px;
  j["max_depth_m"] = max_depth_m;
  j["objects"] = detail::to_json(objects);
  j["composite_fraction"] = composite_fraction;
  j["object_size_m"] = detail::to_json(object_size_m);
  j["object_depth_m"] = detail::to_json(object_depth_m);
  j["background_objects"] = detail::to_json(background_objects);
  j["background_depth_m"] = detail::to_json(background_depth_m);
  j["max_rotation_deg"] = max_rotation_deg;
  j["max_translation_m"] = max_translation_m;
  j["camera_max_rotation_deg"] = camera_max_rotation_deg;
  j["camera_max_translation_m"] = camera_max_translation_m;
  return j;
}

void FlyingConfig::validate(const std::string& p) const {
  using namespace detail;
  if (points <= 0) throw core::ConfigError(p + "points", fmt::format("must be >= 1, got {}", points));
  if (points > 10000000) throw core::ConfigError(p + "points", "at most 10000000");
  if (image_width <= 0) throw core::ConfigError(p + "image_width", fmt::format("must be >= 1, got {}", image_width));
  if (image_height <= 0) throw core::ConfigError(p + "image_height", fmt::format("must be >= 1, got {}", image_height));
  require_positive(p + "focal_px", focal_px);
  require_positive(p + "max_depth_m", max_depth_m);
  require_counts(p + "objects", objects);
  if (objects.hi > 10000) throw core::ConfigError(p + "objects", "at most 10000");
  require_probability(p + "composite_fraction", composite_fraction);
  require_range(p + "object_size_m", object_size_m, 1e-3, 1e3);
  require_range(p + "object_depth_m", object_depth_m, 1e-2, 1e4);
  require_counts(p + "background_objects", background_objects);
  if (background_objects.hi > 1000) throw core::ConfigError(p + "background_objects", "at most 1000");
  require_range(p + "background_depth_m", background_depth_m, 1e-2, 1e4);
  require_range(p + "max_rotation_deg", Range{max_rotation_deg, max_rotation_deg}, 0.0, 180.0);
  require_non_negative(p + "max_translation_m", max_translation_m);
  require_range(p + "camera_max_rotation_deg", Range{camera_max_rotation_deg, camera_max_rotation_deg}, 0.0, 180.0);
  require_non_negative(p + "camera_max_translation_m", camera_max_translation_m);
}

core::FramePair generate_flying_pair(const FlyingConfig& config, std::uint64_t seed) {
  config.validate();
  Random rng(combine_seed(seed, 0x5CE4E));
  const Camera cam{static_cast<double>(config.image_width), static_cast<double>(config.image_height), config.focal_px};
  Isometry3d camera_motion = Isometry3d::Identity();
  const std::vector<FlyingObject> objects = build_scene(config, rng, cam, camera_motion);
  const RayCaster scene1 = snapshot(objects, false);
  const RayCaster scene2 = snapshot(objects, true);
  const Isometry3d camera1 = Isometry3d::Identity();  // frame-1 camera defines the world frame
  const Isometry3d camera2 = camera_motion;
  const Isometry3d camera2_from_world = camera2.inverse();

  const bool depth = config.sampling == FlyingSampling::kDepth;
  const std::vector<Sample> s1 = depth ? depth_samples(config, cam, scene1, camera1, combine_seed(seed, 1))
                                       : surface_samples(config, cam, scene1, camera1, combine_seed(seed, 1));
  const std::vector<Sample> s2 = depth ? depth_samples(config, cam, scene2, camera2, combine_seed(seed, 2))
                                       : surface_samples(config, cam, scene2, camera2, combine_seed(seed, 2));

  core::FramePair pair;
  const auto n1 = static_cast<Eigen::Index>(s1.size());
  const auto n2 = static_cast<Eigen::Index>(s2.size());
  pair.pos1.resize(n1, 3);
  pair.pos2.resize(n2, 3);
  core::Points flow(n1, 3), color1(n1, 3), color2(n2, 3);
  std::vector<std::int32_t> valid(s1.size()), object_id(s1.size()), semantic(s1.size());
  at::parallel_for(0, n1, 256, [&](std::int64_t b, std::int64_t e) {
    for (std::int64_t i = b; i < e; ++i) {
      const Sample& s = s1[static_cast<std::size_t>(i)];
      const FlyingObject& o = objects[static_cast<std::size_t>(s.object)];
      const Eigen::Vector3f p1 = s.world.cast<float>();  // camera 1 = world
      const Vector3d p = p1.cast<double>();
      const Vector3d q_world = o.motion * p;
      const Vector3d q = camera2_from_world * q_world;
      pair.pos1.row(i) = p1.transpose();
      flow.row(i) = (q - p).cast<float>().transpose();
      color1.row(i) = surface_colour(o, scene1.shapes()[static_cast<std::size_t>(s.shape)], s.world).cast<float>().transpose();
      object_id[static_cast<std::size_t>(i)] = o.id;
      semantic[static_cast<std::size_t>(i)] = static_cast<std::int32_t>(o.semantic);
      double u, v;
      bool ok = cam.project(q, u, v) && q.x() <= config.max_depth_m;
      if (ok && depth) {
        const Vector3d origin = camera2.translation();
        const Vector3d d = q_world - origin;
        const double r = d.norm();
        const double tol = 0.02 + 0.002 * r;
        const auto hit = scene2.cast(origin, d / r, 1e-6, r + tol);
        ok = hit && hit->t >= r - tol;
      }
      valid[static_cast<std::size_t>(i)] = ok ? 1 : 0;
    }
  });
  for (Eigen::Index i = 0; i < n2; ++i) {
    const Sample& s = s2[static_cast<std::size_t>(i)];
    const FlyingObject& o = objects[static_cast<std::size_t>(s.object)];
    pair.pos2.row(i) = (camera2_from_world * s.world).cast<float>().transpose();
    color2.row(i) = surface_colour(o, scene2.shapes()[static_cast<std::size_t>(s.shape)], s.world).cast<float>().transpose();
  }
  pair.flow = std::move(flow);
  pair.color1 = std::move(color1);
  pair.color2 = std::move(color2);
  pair.labels["valid"] = std::move(valid);
  pair.labels["object_id"] = std::move(object_id);
  pair.labels["class"] = std::move(semantic);
  // Every object and the backdrop move in this domain.
  pair.labels["moving"] = std::vector<std::int32_t>(s1.size(), 1);
  return pair;
}

}  // namespace sceneflow::sim
