#include "sceneflow/train/train_config.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "json_reader.hpp"
#include "sceneflow/core/error.hpp"

namespace sceneflow::train {

namespace {

using detail::JsonReader;
using nlohmann::json;

template <typename Enum, std::size_t N>
Enum parse_enum(const std::string& text, const std::string& key, const std::pair<const char*, Enum> (&names)[N]) {
  std::string expected;
  for (const auto& [name, value] : names) {
    if (text == name) return value;
    expected += (expected.empty() ? "" : ", ") + std::string(name);
  }
  throw core::ConfigError(key, "unknown value '" + text + "' (expected " + expected + ")");
}

template <typename Enum, std::size_t N>
std::string enum_name(Enum value, const std::pair<const char*, Enum> (&names)[N]) {
  for (const auto& [name, v] : names) {
    if (v == value) return name;
  }
  return names[0].first;
}

constexpr std::pair<const char*, SourceKind> kSourceKinds[] = {{"auto", SourceKind::kAuto},
                                                               {"pairs", SourceKind::kPairs},
                                                               {"sequences", SourceKind::kSequences},
                                                               {"simulate", SourceKind::kSimulate}};
constexpr std::pair<const char*, PointSampling> kSamplings[] = {{"window", PointSampling::kWindow},
                                                                {"random", PointSampling::kRandom},
                                                                {"fps", PointSampling::kFarthestPoint},
                                                                {"patch", PointSampling::kPatch}};
constexpr std::pair<const char*, WindowStart> kWindowStarts[] = {{"random", WindowStart::kRandom},
                                                                 {"aligned", WindowStart::kAligned}};
constexpr std::pair<const char*, WindowPairing> kWindowPairings[] = {{"same", WindowPairing::kSame},
                                                                     {"matched", WindowPairing::kMatched}};
constexpr std::pair<const char*, ObjectiveType> kObjectives[] = {{"supervised", ObjectiveType::kSupervised},
                                                                 {"self_supervised", ObjectiveType::kSelfSupervised},
                                                                 {"mixed", ObjectiveType::kMixed}};
constexpr std::pair<const char*, SupervisedLoss> kSupervisedLosses[] = {
    {"squared", SupervisedLoss::kSquared}, {"epe", SupervisedLoss::kEpe}, {"berhu", SupervisedLoss::kBerhu}};
constexpr std::pair<const char*, BestMetric> kBestMetrics[] = {
    {"auto", BestMetric::kAuto}, {"epe", BestMetric::kEpe}, {"loss", BestMetric::kLoss}};

std::vector<DataSource> read_sources(const json* value, const std::string& key, bool validation) {
  std::vector<DataSource> sources;
  if (!value || value->is_null()) return sources;
  const json list = value->is_array() ? *value : json::array({*value});
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string item_key = fmt::format("{}[{}]", key, i);
    DataSource source;
    if (list[i].is_string()) {
      source.path = list[i].get<std::string>();
    } else if (list[i].is_object()) {
      JsonReader r(list[i], item_key);
      std::string kind = to_string(source.kind);
      r.read("path", source.path);
      r.read("kind", kind);
      r.read("labels", source.labels);
      r.read("stride", source.stride);
      r.read("first_sweep", source.first_sweep);
      r.read("last_sweep", source.last_sweep);
      source.kind = parse_source_kind(kind, r.name("kind"));
      if (source.kind == SourceKind::kSimulate) {
        r.read("preset", source.preset);
        r.read("seed", source.sim_seed);
        r.read("scenes", source.scenes);
        r.read("split", source.split);
        if (const json* sim = r.get("sim")) {
          if (!sim->is_object()) throw core::ConfigError(r.name("sim"), "expected an object of simulator settings");
          source.sim = *sim;
        }
        if (source.preset.empty()) throw core::ConfigError(r.name("preset"), "required for kind simulate");
        detail::require_at_least(r.name("scenes"), source.scenes, 1);
        if (source.path.empty()) source.path = "simulate:" + source.preset;
      }
      r.finish();
      detail::require_at_least(r.name("stride"), source.stride, 1);
      detail::require_at_least(r.name("first_sweep"), source.first_sweep, 0);
      detail::require_at_least(r.name("last_sweep"), source.last_sweep, -1);
      if (source.last_sweep >= 0 && source.last_sweep < source.first_sweep + source.stride) {
        throw core::ConfigError(r.name("last_sweep"),
                                fmt::format("must be -1 or >= first_sweep + stride ({}), got {}",
                                            source.first_sweep + source.stride, source.last_sweep));
      }
      if (source.has_sweep_range() && source.kind != SourceKind::kSequences && source.kind != SourceKind::kAuto) {
        throw core::ConfigError(r.name("first_sweep"), "a sweep range applies to kind sequences only");
      }
    } else {
      throw core::ConfigError(item_key, "expected a folder path or an object with \"path\"");
    }
    if (source.path.empty()) throw core::ConfigError(item_key + ".path", "must name a folder");
    if (validation && source.kind == SourceKind::kSimulate && source.split == "test") {
      throw core::ConfigError(item_key + ".split", "validation never uses a test split");
    }
    if (validation && source.kind != SourceKind::kSimulate) {
      const std::filesystem::path p = std::filesystem::path(source.path).lexically_normal();
      const std::string leaf = (p.has_filename() ? p.filename() : p.parent_path().filename()).string();
      if (leaf == "test") {
        throw core::ConfigError(item_key + ".path", "'" + source.path +
                                                        "' is a test split; validate on held-out training "
                                                        "scenes (data.val_fraction) or a val split");
      }
    }
    sources.push_back(std::move(source));
  }
  return sources;
}

// A float config value as the shortest decimal that reads back to it (-1.4, not -1.3999999761581421).
double float_value(float value) { return std::stod(fmt::format("{}", value)); }

json sources_to_json(const std::vector<DataSource>& sources) {
  json out = json::array();
  for (const auto& s : sources) {
    json j = {{"path", s.path}, {"kind", to_string(s.kind)}, {"labels", s.labels}, {"stride", s.stride}};
    if (s.has_sweep_range()) {
      j["first_sweep"] = s.first_sweep;
      j["last_sweep"] = s.last_sweep;
    }
    if (s.kind == SourceKind::kSimulate) {
      j["preset"] = s.preset;
      j["seed"] = s.sim_seed;
      j["scenes"] = s.scenes;
      j["split"] = s.split;
      j["sim"] = s.sim;
    }
    out.push_back(j);
  }
  return out;
}

AugmentConfig read_augment(const json& j) {
  AugmentConfig a;
  JsonReader r(j, "data.augment");
  std::vector<double> scale = {a.scale_min, a.scale_max};
  r.read("rotate_z_deg", a.rotate_z_deg);
  r.read("mirror_prob", a.mirror_prob);
  if (const json* value = r.get("scale")) {
    if (!value->is_array() || value->size() != 2 || !(*value)[0].is_number() || !(*value)[1].is_number()) {
      throw core::ConfigError("data.augment.scale", "must be [min, max] with 0 < min <= max");
    }
    scale = {(*value)[0].get<double>(), (*value)[1].get<double>()};
  }
  r.finish();
  if (!(a.rotate_z_deg >= 0.0 && a.rotate_z_deg <= 180.0)) {
    throw core::ConfigError("data.augment.rotate_z_deg", fmt::format("must lie in [0, 180], got {}", a.rotate_z_deg));
  }
  detail::require_unit_interval("data.augment.mirror_prob", a.mirror_prob);
  if (scale.size() != 2 || !(scale[0] > 0.0 && scale[0] <= scale[1] && std::isfinite(scale[1]))) {
    throw core::ConfigError("data.augment.scale", "must be [min, max] with 0 < min <= max");
  }
  a.scale_min = scale[0];
  a.scale_max = scale[1];
  return a;
}

DataConfig read_data(const json& j) {
  DataConfig d;
  JsonReader r(j, "data");
  d.train = read_sources(r.get("train"), "data.train", false);
  d.val = read_sources(r.get("val"), "data.val", true);
  std::string sampling = to_string(d.sampling), window_start = to_string(d.window_start);
  std::string window_pairing = to_string(d.window_pairing);
  std::string ground = data::to_string(d.ground.method);
  r.read("val_fraction", d.val_fraction);
  r.read("val_scenes", d.val_scenes);
  r.read("num_points", d.num_points);
  r.read("sampling", sampling);
  r.read("window_start", window_start);
  r.read("window_pairing", window_pairing);
  r.read("ground", ground);
  double height = d.ground.height_threshold, inlier = d.ground.ransac.inlier_distance;
  double candidate_max_z = d.ground.ransac.candidate_max_z;
  r.read("height_threshold", height);
  r.read("ransac_inlier_distance", inlier);
  r.read("ransac_candidate_max_z", candidate_max_z);
  r.read("crop_fov_deg", d.crop_fov_deg);
  r.read("patch_moving_share", d.patch_moving_share);
  r.read("patch_moving_min_m", d.patch_moving_min_m);
  r.read("patch_unexplained_share", d.patch_unexplained_share);
  r.read("patch_unexplained_min_m", d.patch_unexplained_min_m);
  r.read("patch_unexplained_max_range_m", d.patch_unexplained_max_range_m);
  r.read("label_warp_share", d.label_warp_share);
  std::string features = data::to_string(d.features);
  r.read("features", features);
  std::string ego = registration::to_string(d.ego_motion);
  r.read("ego_motion", ego);
  r.read("icp_voxel", d.icp_voxel);
  if (const json* augment = r.get("augment")) d.augment = read_augment(*augment);
  r.read("drop_non_finite", d.drop_non_finite);
  r.read("cache_size", d.cache_size);
  r.read("workers", d.workers);
  r.finish();
  if (d.train.empty()) throw core::ConfigError("data.train", "required: at least one training data folder");
  if (!(d.val_fraction >= 0 && d.val_fraction <= 0.5)) {
    throw core::ConfigError("data.val_fraction", fmt::format("must lie in [0, 0.5], got {}", d.val_fraction));
  }
  detail::require_at_least("data.val_scenes", d.val_scenes, 0);
  detail::require_at_least("data.num_points", d.num_points, 1);
  d.ego_motion = registration::parse_ego_motion(ego, "data.ego_motion");
  d.features = data::parse_input_features(features, "data.features");
  d.sampling = parse_point_sampling(sampling, "data.sampling");
  d.window_start = parse_window_start(window_start, "data.window_start");
  d.window_pairing = parse_window_pairing(window_pairing, "data.window_pairing");
  d.ground.method = data::parse_ground_removal(ground, "data.ground");
  d.ground.height_threshold = static_cast<float>(height);
  detail::require_positive("data.ransac_inlier_distance", inlier);
  d.ground.ransac.inlier_distance = static_cast<float>(inlier);
  d.ground.ransac.candidate_max_z = static_cast<float>(candidate_max_z);
  if (!(d.crop_fov_deg > 0.0 && d.crop_fov_deg <= 360.0)) {
    throw core::ConfigError("data.crop_fov_deg", fmt::format("must lie in (0, 360], got {}", d.crop_fov_deg));
  }
  if (!(d.patch_moving_share >= 0.0 && d.patch_moving_share <= 1.0)) {
    throw core::ConfigError("data.patch_moving_share", fmt::format("must lie in [0, 1], got {}", d.patch_moving_share));
  }
  if (d.patch_moving_share > 0.0 && d.sampling != PointSampling::kPatch) {
    throw core::ConfigError("data.patch_moving_share", "needs data.sampling \"patch\"");
  }
  detail::require_positive("data.patch_moving_min_m", d.patch_moving_min_m);
  detail::require_unit_interval("data.patch_unexplained_share", d.patch_unexplained_share);
  if (d.patch_unexplained_share > 0.0 && d.sampling != PointSampling::kPatch) {
    throw core::ConfigError("data.patch_unexplained_share", "needs data.sampling \"patch\"");
  }
  detail::require_positive("data.patch_unexplained_min_m", d.patch_unexplained_min_m);
  detail::require_positive("data.patch_unexplained_max_range_m", d.patch_unexplained_max_range_m);
  detail::require_unit_interval("data.label_warp_share", d.label_warp_share);
  if (!(d.icp_voxel >= 0.0 && std::isfinite(d.icp_voxel))) {
    throw core::ConfigError("data.icp_voxel", fmt::format("must be a finite number >= 0, got {}", d.icp_voxel));
  }
  if (d.icp_voxel > 0.0 && d.ego_motion != registration::EgoMotion::kIcp) {
    throw core::ConfigError("data.icp_voxel", "needs data.ego_motion \"icp\"");
  }
  detail::require_at_least("data.cache_size", d.cache_size, 0);
  detail::require_at_least("data.workers", d.workers, 1);
  if (d.workers > 64) throw core::ConfigError("data.workers", fmt::format("must be <= 64, got {}", d.workers));
  return d;
}

ObjectiveConfig read_objective(const json& j) {
  ObjectiveConfig o;
  JsonReader r(j, "objective");
  std::string type = to_string(o.type);
  std::string supervised_loss = to_string(o.supervised_loss);
  r.read("type", type);
  r.read("supervised_loss", supervised_loss);
  r.read("berhu_threshold", o.berhu_threshold);
  r.read("w_nn", o.self_supervised.w_nn);
  r.read("w_cycle", o.self_supervised.w_cycle);
  r.read("lambda", o.self_supervised.lambda);
  r.read("flip_prob", o.flip_prob);
  r.read("w_supervised", o.w_supervised);
  r.read("w_gate", o.w_gate);
  r.read("gate_threshold", o.gate_threshold);
  r.read("gate_shapes_features", o.gate_shapes_features);
  r.finish();
  o.type = parse_objective_type(type, "objective.type");
  o.supervised_loss = parse_supervised_loss(supervised_loss, "objective.supervised_loss");
  detail::require_positive("objective.berhu_threshold", o.berhu_threshold);
  if (o.type != ObjectiveType::kSupervised) o.self_supervised.validate("objective");
  detail::require_unit_interval("objective.flip_prob", o.flip_prob);
  if (o.type == ObjectiveType::kMixed) detail::require_positive("objective.w_supervised", o.w_supervised);
  detail::require_non_negative("objective.w_gate", o.w_gate);
  if (o.w_gate > 0 && !o.uses_labels()) {
    throw core::ConfigError("objective.w_gate", "the gate term needs labels: use a supervised or mixed objective");
  }
  detail::require_positive("objective.gate_threshold", o.gate_threshold);
  return o;
}

OptimConfig read_optim(const json& j) {
  OptimConfig o;
  JsonReader r(j, "optim");
  r.read("lr", o.lr);
  r.read("beta1", o.beta1);
  r.read("beta2", o.beta2);
  r.read("eps", o.eps);
  r.read("weight_decay", o.weight_decay);
  r.read("grad_clip", o.grad_clip);
  r.read("lr_decay", o.lr_decay);
  r.read("lr_decay_every", o.lr_decay_every);
  r.read("lr_min", o.lr_min);
  r.read("warmup_steps", o.warmup_steps);
  r.read("gate_lr_scale", o.gate_lr_scale);
  r.finish();
  detail::require_positive("optim.gate_lr_scale", o.gate_lr_scale);
  detail::require_positive("optim.lr", o.lr);
  for (const auto& [key, value] : {std::pair{"optim.beta1", o.beta1}, std::pair{"optim.beta2", o.beta2}}) {
    if (!(value >= 0 && value < 1)) throw core::ConfigError(key, fmt::format("must lie in [0,1), got {}", value));
  }
  detail::require_positive("optim.eps", o.eps);
  detail::require_non_negative("optim.weight_decay", o.weight_decay);
  detail::require_non_negative("optim.grad_clip", o.grad_clip);
  if (!(o.lr_decay > 0 && o.lr_decay <= 1)) {
    throw core::ConfigError("optim.lr_decay", fmt::format("must lie in (0,1], got {}", o.lr_decay));
  }
  detail::require_at_least("optim.lr_decay_every", o.lr_decay_every, 0);
  detail::require_non_negative("optim.lr_min", o.lr_min);
  detail::require_at_least("optim.warmup_steps", o.warmup_steps, 0);
  return o;
}

ScheduleConfig read_schedule(const json& j) {
  ScheduleConfig s;
  JsonReader r(j, "schedule");
  std::string best = to_string(s.best_metric);
  r.read("steps", s.steps);
  r.read("batch_size", s.batch_size);
  r.read("log_every", s.log_every);
  r.read("val_every", s.val_every);
  r.read("checkpoint_every", s.checkpoint_every);
  r.read("keep_every", s.keep_every);
  r.read("best_metric", best);
  r.read("val_gate_threshold", s.val_gate_threshold);
  r.finish();
  detail::require_at_least("schedule.steps", s.steps, 1);
  detail::require_at_least("schedule.batch_size", s.batch_size, 1);
  detail::require_at_least("schedule.log_every", s.log_every, 1);
  detail::require_at_least("schedule.val_every", s.val_every, 0);
  detail::require_at_least("schedule.checkpoint_every", s.checkpoint_every, 1);
  detail::require_at_least("schedule.keep_every", s.keep_every, 0);
  s.best_metric = parse_best_metric(best, "schedule.best_metric");
  if (!(s.val_gate_threshold >= 0.0 && s.val_gate_threshold < 1.0)) {
    throw core::ConfigError("schedule.val_gate_threshold",
                            fmt::format("must lie in [0, 1), got {}", s.val_gate_threshold));
  }
  return s;
}

}  // namespace

SourceKind parse_source_kind(const std::string& text, const std::string& key) {
  return parse_enum(text, key, kSourceKinds);
}
std::string to_string(SourceKind kind) { return enum_name(kind, kSourceKinds); }
PointSampling parse_point_sampling(const std::string& text, const std::string& key) {
  return parse_enum(text, key, kSamplings);
}
std::string to_string(PointSampling sampling) { return enum_name(sampling, kSamplings); }
WindowStart parse_window_start(const std::string& text, const std::string& key) {
  return parse_enum(text, key, kWindowStarts);
}
std::string to_string(WindowStart start) { return enum_name(start, kWindowStarts); }
WindowPairing parse_window_pairing(const std::string& text, const std::string& key) {
  return parse_enum(text, key, kWindowPairings);
}
std::string to_string(WindowPairing pairing) { return enum_name(pairing, kWindowPairings); }
ObjectiveType parse_objective_type(const std::string& text, const std::string& key) {
  return parse_enum(text, key, kObjectives);
}
std::string to_string(ObjectiveType type) { return enum_name(type, kObjectives); }
BestMetric parse_best_metric(const std::string& text, const std::string& key) {
  return parse_enum(text, key, kBestMetrics);
}
std::string to_string(BestMetric metric) { return enum_name(metric, kBestMetrics); }
SupervisedLoss parse_supervised_loss(const std::string& text, const std::string& key) {
  return parse_enum(text, key, kSupervisedLosses);
}
std::string to_string(SupervisedLoss loss) { return enum_name(loss, kSupervisedLosses); }

double OptimConfig::learning_rate(std::int64_t step) const {
  step = std::max<std::int64_t>(step, 1);
  double rate = lr;
  if (lr_decay_every > 0 && lr_decay != 1.0) {
    const auto decays = static_cast<double>((step - 1) / lr_decay_every);
    rate = std::max(lr_min, lr * std::pow(lr_decay, decays));
  }
  if (warmup_steps > 0 && step < warmup_steps) {
    rate *= static_cast<double>(step) / static_cast<double>(warmup_steps);
  }
  return rate;
}

TrainConfig train_config_from_json(const json& j) {
  TrainConfig c;
  JsonReader r(j, "");
  r.read("seed", c.seed);
  if (const json* p = r.get("precision")) {
    if (!p->is_string() || (*p != "float32" && *p != "float64")) {
      throw core::ConfigError("precision", "must be \"float32\" or \"float64\", got " + p->dump());
    }
    c.precision = *p == "float64" ? Precision::kFloat64 : Precision::kFloat32;
  }
  const json* data = r.get("data");
  if (!data) throw core::ConfigError("data", "required: the config has no data section");
  c.data = read_data(*data);
  if (const json* model = r.get("model"); model && !model->is_null()) {
    c.model = nn::flownet3d_options_from_json(*model, "model");
    c.model->validate("model");
  }
  if (const json* o = r.get("init")) {
    JsonReader init(*o, "init");
    init.read("zero_head", c.init.zero_head);
    init.finish();
  }
  if (const json* o = r.get("objective")) c.objective = read_objective(*o);
  if (const json* o = r.get("optim")) c.optim = read_optim(*o);
  if (const json* o = r.get("schedule")) c.schedule = read_schedule(*o);
  r.finish();
  if (c.model && c.model->sa1().npoint() > c.data.num_points) {
    throw core::ConfigError("data.num_points", fmt::format("must be >= model.sa1.npoint ({}), got {}",
                                                           c.model->sa1().npoint(), c.data.num_points));
  }
  return c;
}

json train_config_to_json(const TrainConfig& c) {
  json data = {{"train", sources_to_json(c.data.train)},
               {"val", sources_to_json(c.data.val)},
               {"val_fraction", c.data.val_fraction},
               {"val_scenes", c.data.val_scenes},
               {"num_points", c.data.num_points},
               {"sampling", to_string(c.data.sampling)},
               {"window_start", to_string(c.data.window_start)},
               {"window_pairing", to_string(c.data.window_pairing)},
               {"ground", data::to_string(c.data.ground.method)},
               {"height_threshold", float_value(c.data.ground.height_threshold)},
               {"ransac_inlier_distance", float_value(c.data.ground.ransac.inlier_distance)},
               {"ransac_candidate_max_z", float_value(c.data.ground.ransac.candidate_max_z)},
               {"crop_fov_deg", c.data.crop_fov_deg},
               {"patch_moving_share", c.data.patch_moving_share},
               {"patch_moving_min_m", c.data.patch_moving_min_m},
               {"patch_unexplained_share", c.data.patch_unexplained_share},
               {"patch_unexplained_min_m", c.data.patch_unexplained_min_m},
               {"patch_unexplained_max_range_m", c.data.patch_unexplained_max_range_m},
               {"label_warp_share", c.data.label_warp_share},
               {"features", data::to_string(c.data.features)},
               {"ego_motion", registration::to_string(c.data.ego_motion)},
               {"icp_voxel", c.data.icp_voxel},
               {"augment",
                {{"rotate_z_deg", c.data.augment.rotate_z_deg},
                 {"mirror_prob", c.data.augment.mirror_prob},
                 {"scale", {c.data.augment.scale_min, c.data.augment.scale_max}}}},
               {"drop_non_finite", c.data.drop_non_finite},
               {"cache_size", c.data.cache_size},
               {"workers", c.data.workers}};
  const auto& ss = c.objective.self_supervised;
  json objective = {{"type", to_string(c.objective.type)},
                    {"supervised_loss", to_string(c.objective.supervised_loss)},
                    {"berhu_threshold", c.objective.berhu_threshold},
                    {"w_nn", ss.w_nn},
                    {"w_cycle", ss.w_cycle},
                    {"lambda", ss.lambda},
                    {"flip_prob", c.objective.flip_prob},
                    {"w_supervised", c.objective.w_supervised},
                    {"w_gate", c.objective.w_gate},
                    {"gate_threshold", c.objective.gate_threshold},
                    {"gate_shapes_features", c.objective.gate_shapes_features}};
  const auto& o = c.optim;
  json optim = {{"lr", o.lr},
                {"beta1", o.beta1},
                {"beta2", o.beta2},
                {"eps", o.eps},
                {"weight_decay", o.weight_decay},
                {"grad_clip", o.grad_clip},
                {"lr_decay", o.lr_decay},
                {"lr_decay_every", o.lr_decay_every},
                {"lr_min", o.lr_min},
                {"warmup_steps", o.warmup_steps},
                {"gate_lr_scale", o.gate_lr_scale}};
  const auto& s = c.schedule;
  json schedule = {{"steps", s.steps},
                   {"batch_size", s.batch_size},
                   {"log_every", s.log_every},
                   {"val_every", s.val_every},
                   {"checkpoint_every", s.checkpoint_every},
                   {"keep_every", s.keep_every},
                   {"best_metric", to_string(s.best_metric)},
                   {"val_gate_threshold", s.val_gate_threshold}};
  json out = {{"seed", c.seed}, {"init", {{"zero_head", c.init.zero_head}}},
              {"data", data},   {"objective", objective},
              {"optim", optim}, {"schedule", schedule}};
  if (c.model) out["model"] = nn::flownet3d_options_to_json(*c.model);
  // Written only when not the default, so that the configs (and stored checkpoints) of float32 runs stay as they were.
  if (c.precision == Precision::kFloat64) out["precision"] = "float64";
  return out;
}

}  // namespace sceneflow::train
