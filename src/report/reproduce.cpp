#include "sceneflow/report/reproduce.hpp"

#include <fmt/core.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>

#include "report_writer.hpp"
#include "sceneflow/core/error.hpp"
#include "sceneflow/core/json_config.hpp"
#include "sceneflow/eval/evaluate.hpp"
#include "sceneflow/io/atomic_file.hpp"
#include "sceneflow/io/npz.hpp"
#include "sceneflow/io/pair_file.hpp"
#include "sceneflow/nn/model_file.hpp"
#include "sceneflow/report/analysis.hpp"
#include "sceneflow/sim/dataset.hpp"
#include "sceneflow/train/trainer.hpp"

namespace sceneflow::report {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// ---------------------------------------------------------------- profile

Profile parse_profile(const json& j) {
  core::reject_unknown_keys(j, {"name", "description", "tables", "seeds", "ablation_seeds", "data_seed", "data",
                                "num_points", "batch_size", "steps", "val_every", "render_scenes", "pretrain", "protocol",
                                "nuscenes_crop_fov_deg", "optim", "ego_motion"},
                            "profile");
  Profile p;
  const auto get = [&j](const char* key, auto fallback) {
    return j.contains(key) ? j.at(key).get<decltype(fallback)>() : fallback;
  };
  try {
    p.name = get("name", std::string("custom"));
    p.description = get("description", std::string());
    p.tables = get("tables", std::vector<std::string>{"table1"});
    p.seeds = get("seeds", std::vector<std::uint64_t>{1});
    p.ablation_seeds = get("ablation_seeds", std::vector<std::uint64_t>{p.seeds.front()});
    p.data_seed = get("data_seed", std::uint64_t{7});
    p.data = get("data", json::object());
    p.num_points = get("num_points", std::int64_t{2048});
    p.batch_size = get("batch_size", std::int64_t{8});
    p.steps = get("steps", json::object());
    p.val_every = get("val_every", std::int64_t{0});
    p.render_scenes = get("render_scenes", std::int64_t{2});
    p.pretrain = get("pretrain", json::object());
    p.protocol = get("protocol", std::string("chunks"));
    p.nuscenes_crop_fov_deg = get("nuscenes_crop_fov_deg", 360.0);
    p.optim = get("optim", json::object());
    p.ego_motion = get("ego_motion", std::string("none"));
  } catch (const json::exception& e) {
    throw core::ConfigError("profile", std::string("wrong type: ") + e.what());
  }
  for (const auto& t : p.tables) {
    if (t != "table1" && t != "ablation" && t != "leave_one_out" && t != "lambda") {
      throw core::ConfigError("profile.tables", "unknown table '" + t + "' (table1, ablation, leave_one_out, lambda)");
    }
  }
  if (p.protocol != "chunks" && p.protocol != "interpolate" && p.protocol != "patches") {
    throw core::ConfigError("profile.protocol", "must be chunks, interpolate or patches, got '" + p.protocol + "'");
  }
  registration::parse_ego_motion(p.ego_motion, "profile.ego_motion");
  if (!(p.nuscenes_crop_fov_deg > 0 && p.nuscenes_crop_fov_deg <= 360)) {
    throw core::ConfigError("profile.nuscenes_crop_fov_deg", "must lie in (0, 360]");
  }
  if (!p.optim.is_object()) throw core::ConfigError("profile.optim", "must be an object of optim keys");
  if (p.seeds.empty()) throw core::ConfigError("profile.seeds", "needs at least one seed");
  if (p.num_points <= 0) throw core::ConfigError("profile.num_points", "must be positive");
  if (p.batch_size <= 0) throw core::ConfigError("profile.batch_size", "must be positive");
  for (const char* key : {"nuscenes", "kitti"}) {
    if (!p.steps.contains(key) || !p.steps[key].is_number_integer() || p.steps[key].get<std::int64_t>() <= 0) {
      throw core::ConfigError(std::string("profile.steps.") + key, "must be a positive integer");
    }
  }
  return p;
}

// ---------------------------------------------------------------- state

class Stages {
 public:
  Stages(fs::path path, std::function<void(const std::string&)> log) : path_(std::move(path)), log_(std::move(log)) {
    if (fs::exists(path_)) state_ = core::load_json_file(path_.string());
    if (!state_.contains("stages")) state_["stages"] = json::object();
  }

  bool done(const std::string& name) const { return state_["stages"].contains(name); }

  // Runs `work` unless the stage finished before; records its wall time.
  void run(const std::string& name, const std::function<void()>& work) {
    if (done(name)) {
      say(fmt::format("[skip] {} (done in an earlier run)", name));
      return;
    }
    say(fmt::format("[run ] {}", name));
    const auto start = std::chrono::steady_clock::now();
    work();
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    state_["stages"][name] = {{"seconds", seconds}};
    const std::string text = state_.dump(2);
    io::write_file_atomically(path_.string(), std::vector<std::uint8_t>(text.begin(), text.end()));
    say(fmt::format("[done] {} in {:.0f} s", name, seconds));
  }

  const json& state() const { return state_; }
  void say(const std::string& line) const {
    if (log_) log_(line);
  }

 private:
  fs::path path_;
  std::function<void(const std::string&)> log_;
  json state_;
};

// ---------------------------------------------------------------- experiments

/// A self-supervised configuration of the ablations.
struct Variant {
  std::string name;
  double w_nn = 1, w_cycle = 1, lambda = 0.5, flip = 0.5;
};

const std::vector<Variant>& variants() {
  static const std::vector<Variant> kVariants = {
      {"full", 1, 1, 0.5, 0.5},
      {"no-flip", 1, 1, 0.5, 0.0},
      {"no-flip-no-anchor", 1, 1, 1.0, 0.0},
      {"nn-only", 1, 0, 0.5, 0.0},
      {"no-nn", 0, 1, 0.5, 0.5},
      {"no-cycle", 1, 0, 0.5, 0.5},
      {"no-anchor", 1, 1, 1.0, 0.5},
      {"lambda-0", 1, 1, 0.0, 0.5},
      {"lambda-0.25", 1, 1, 0.25, 0.5},
      {"lambda-0.75", 1, 1, 0.75, 0.5},
  };
  return kVariants;
}

const Variant& variant(const std::string& name) {
  for (const auto& v : variants()) {
    if (v.name == name) return v;
  }
  throw core::Error("unknown variant " + name);
}

class Pipeline {
 public:
  Pipeline(Profile profile, ReproduceOptions options)
      : p_(std::move(profile)),
        o_(std::move(options)),
        out_(o_.out_dir),
        stages_(out_ / "state.json", o_.log) {}

  json run();

 private:
  fs::path data_dir(const std::string& preset) const { return out_ / "data" / preset; }

  void make_data(const std::string& preset) {
    stages_.run("data/" + preset, [&] {
      sim::DatasetSpec spec = sim::DatasetSpec::defaults(sim::parse_dataset_preset(preset));
      json overrides = p_.data.contains(preset) ? p_.data[preset] : json::object();
      overrides["seed"] = p_.data_seed;
      spec.apply_json(overrides);
      fs::remove_all(data_dir(preset));
      sim::write_dataset(spec, data_dir(preset).string());
    });
  }

  json data_section(const std::string& preset, bool labels) const {
    json d;
    if (preset == "kitti-like") {
      d["train"] = json::array({{{"path", (data_dir(preset) / "train").string()}, {"kind", "pairs"}, {"labels", labels}}});
      d["ground"] = "labels";
      d["val_fraction"] = p_.val_every > 0 ? 0.1 : 0.0;
    } else if (preset == "nuscenes-like") {
      d["train"] = json::array({{{"path", (data_dir(preset) / "train").string()}, {"kind", "sequences"}, {"labels", false}}});
      if (p_.val_every > 0) {
        d["val"] = json::array({{{"path", (data_dir(preset) / "val").string()}, {"kind", "sequences"}, {"labels", false}}});
      }
      d["ground"] = "height";
      d["height_threshold"] = -1.4;
      d["crop_fov_deg"] = p_.nuscenes_crop_fov_deg;
      // Sweeps in firing order: the same index window of the next sweep lies elsewhere, so pick it by geometry.
      d["window_pairing"] = "matched";
    } else {  // flying
      d["train"] = json::array({{{"path", (data_dir(preset) / "train").string()}, {"kind", "pairs"}, {"labels", true}}});
      d["val"] = json::array({{{"path", (data_dir(preset) / "val").string()}, {"kind", "pairs"}, {"labels", true}}});
      d["ground"] = "none";
    }
    d["num_points"] = p_.num_points;
    d["sampling"] = preset == "flying" || p_.protocol == "interpolate" ? "random"
                    : p_.protocol == "patches"                         ? "patch"
                                                                        : "window";
    if (preset != "flying") d["ego_motion"] = p_.ego_motion;
    return d;
  }

  json schedule(std::int64_t steps) const {
    return {{"steps", steps},
            {"batch_size", p_.batch_size},
            {"log_every", std::max<std::int64_t>(1, steps / 50)},
            {"val_every", p_.val_every},
            {"checkpoint_every", std::max<std::int64_t>(1, steps / 10)}};
  }

  static json self_supervised(const Variant& v) {
    return {{"type", "self_supervised"}, {"w_nn", v.w_nn}, {"w_cycle", v.w_cycle}, {"lambda", v.lambda}, {"flip_prob", v.flip}};
  }

  // One `train` run; returns its last model. Resumes an interrupted run.
  std::string train(const std::string& name, json config, const std::string& init, std::uint64_t seed) {
    const fs::path dir = out_ / "runs" / name;
    const std::string model = (dir / "model-last.pt").string();
    stages_.run("train/" + name, [&] {
      config["seed"] = seed;
      train::TrainRunOptions run;
      run.out_dir = dir.string();
      run.device = o_.device;
      run.resume = fs::exists(dir / "checkpoint.pt");
      run.init_model = run.resume ? std::string() : init;  // a resumed run continues from its checkpoint
      if (o_.on_record) run.on_record = [this, name](const json& r) { o_.on_record(name, r); };
      const train::TrainSummary s = train::run_training(run.resume ? json() : config, run);
      if (!s.finished) throw core::Error("training run " + name + " stopped at step " + std::to_string(s.last_step));
    });
    return model;
  }

  std::string nuscenes_stage(const Variant& v, std::uint64_t seed) {
    json c = {{"data", data_section("nuscenes-like", false)}, {"objective", self_supervised(v)},
              {"schedule", schedule(p_.steps["nuscenes"].get<std::int64_t>())}};
    if (!p_.optim.empty()) c["optim"] = p_.optim;
    return train(fmt::format("nuscenes-self-{}-s{}", v.name, seed), c, pretrained_, seed);
  }

  std::string kitti_stage(const std::string& name, const std::string& init, bool supervised, const Variant& v,
                          std::uint64_t seed) {
    json c = {{"data", data_section("kitti-like", supervised)},
              {"objective", supervised ? json{{"type", "supervised"}} : self_supervised(v)},
              {"schedule", schedule(p_.steps["kitti"].get<std::int64_t>())}};
    if (!p_.optim.empty()) c["optim"] = p_.optim;
    return train(fmt::format("{}-s{}", name, seed), c, init, seed);
  }

  // Scores a model (or baseline) on the kitti-like test split; keeps per-point records for the figures.
  json evaluate(const std::string& name, const std::string& model_path, bool keep_points) {
    const fs::path result_path = out_ / "eval" / (name + ".json");
    const fs::path points_path = out_ / "eval" / (name + "-points.npz");
    stages_.run("eval/" + name, [&] {
      fs::create_directories(out_ / "eval");
      data::GroundRemovalOptions ground;
      ground.method = data::GroundRemoval::kLabels;
      eval::Predictor predictor;
      if (model_path == "zero") {
        predictor = eval::zero_flow_predictor(ground);
      } else if (model_path == "icp") {
        predictor = eval::icp_predictor(ground);
      } else {
        infer::InferenceOptions inference;
        inference.protocol = infer::parse_protocol(p_.protocol, "profile.protocol");
        inference.sampling = infer::Sampling::kRandom;  // as the training subsets
        inference.ego.source = registration::parse_ego_motion(p_.ego_motion, "profile.ego_motion");
        inference.num_points = p_.num_points;
        inference.batch_size = p_.batch_size;
        inference.ground = ground;
        inference.device = o_.device;
        predictor = eval::model_predictor(nn::load_model(model_path), inference);
      }
      PointRecords records;
      const eval::Predictor recording = [&](const core::FramePair& pair) {
        infer::FlowPrediction prediction = predictor(pair);
        if (keep_points) records.add(pair, prediction);
        return prediction;
      };
      const auto result = eval::evaluate(test_files_, recording);
      json j = result.to_json(false);
      j["model"] = model_path;
      const std::string text = j.dump(2);
      io::write_file_atomically(result_path.string(), std::vector<std::uint8_t>(text.begin(), text.end()));
      if (keep_points) records.save(points_path.string());
    });
    json j = core::load_json_file(result_path.string());
    if (keep_points) points_[name] = PointRecords::load(points_path.string());
    return j;
  }

  Profile p_;
  ReproduceOptions o_;
  fs::path out_;
  Stages stages_;
  std::string pretrained_;
  std::vector<std::string> test_files_;
  std::map<std::string, PointRecords> points_;
};

json Pipeline::run() {
  // Checked before any data is written.
  if (!o_.from_scratch && (o_.pretrained.empty() || !fs::exists(o_.pretrained))) {
    throw core::FileError(o_.pretrained.empty() ? "--pretrained" : o_.pretrained,
                          "pre-trained model not found (use --from-scratch to re-create it)");
  }
  if (!o_.from_scratch) nn::read_model_options(o_.pretrained);  // a file that is not a model fails here, early
  fs::create_directories(out_);
  const auto wall_start = std::chrono::steady_clock::now();
  make_data("kitti-like");
  make_data("nuscenes-like");
  test_files_ = eval::list_pair_files((data_dir("kitti-like") / "test").string());

  // Stage 0: the supervised pre-trained model (shipped, or re-created on the flying domain).
  if (o_.from_scratch) {
    make_data("flying");
    json c = {{"data", data_section("flying", true)},
              {"objective", {{"type", "supervised"}}},
              {"schedule", schedule(p_.steps.value("pretrain", std::int64_t{2000}))}};
    if (p_.pretrain.contains("config")) {
      // The training config the shipped model was made with, on this run's flying data.
      const json data = c["data"];
      c = core::load_json_file(p_.pretrain["config"].get<std::string>());
      c["data"]["train"] = data["train"];
      c["data"]["val"] = data["val"];
    }
    if (p_.pretrain.contains("model")) c["model"] = p_.pretrain["model"];
    if (p_.pretrain.contains("optim")) c["optim"] = p_.pretrain["optim"];
    if (!c.contains("model") && fs::exists(o_.pretrained)) {
      // The shipped model's architecture, so that both routes give comparable rows.
      c["model"] = nn::flownet3d_options_to_json(nn::read_model_options(o_.pretrained));
    }
    pretrained_ = train("pretrain-flying", c, "", p_.data_seed);
  } else {
    pretrained_ = o_.pretrained;  // checked at the start
  }

  ReportInputs inputs;
  inputs.profile = p_;
  inputs.eval["zero flow"] = evaluate("baseline-zero", "zero", false);
  inputs.eval["ICP (rigid)"] = evaluate("baseline-icp", "icp", false);
  inputs.eval["no-finetune"] = evaluate("no-finetune", pretrained_, true);

  const Variant& full = variant("full");
  const bool table1 = std::find(p_.tables.begin(), p_.tables.end(), "table1") != p_.tables.end();
  for (std::uint64_t seed : p_.seeds) {
    if (!table1) break;
    const std::string s = fmt::format("-s{}", seed);
    const bool first = seed == p_.seeds.front();
    inputs.eval["kitti-sup" + s] = evaluate("kitti-sup" + s, kitti_stage("kitti-sup", pretrained_, true, full, seed), first);
    inputs.eval["kitti-self" + s] = evaluate("kitti-self" + s, kitti_stage("kitti-self", pretrained_, false, full, seed), false);
    const std::string nus = nuscenes_stage(full, seed);
    inputs.eval["nus-self+kitti-self" + s] =
        evaluate("nus-self+kitti-self" + s, kitti_stage("nus-self+kitti-self-full", nus, false, full, seed), first);
    inputs.eval["nus-self+kitti-sup" + s] =
        evaluate("nus-self+kitti-sup" + s, kitti_stage("nus-self+kitti-sup", nus, true, full, seed), first);
    inputs.runs_for_curves.push_back(fmt::format("nuscenes-self-full-s{}", seed));
    inputs.runs_for_curves.push_back(fmt::format("nus-self+kitti-sup-s{}", seed));
  }

  // The ablations: self-supervised nuScenes-like then KITTI-like, per variant.
  std::vector<std::string> wanted;
  const auto want = [&](std::initializer_list<const char*> names) {
    for (const char* n : names) {
      if (std::find(wanted.begin(), wanted.end(), n) == wanted.end()) wanted.push_back(n);
    }
  };
  for (const auto& t : p_.tables) {
    if (t == "ablation") want({"full", "no-flip", "no-flip-no-anchor", "nn-only"});
    if (t == "leave_one_out") want({"full", "no-nn", "no-cycle", "no-anchor", "no-flip"});
    if (t == "lambda") want({"lambda-0", "lambda-0.25", "full", "lambda-0.75", "no-anchor"});
  }
  for (std::uint64_t seed : p_.ablation_seeds) {
    for (const auto& name : wanted) {
      const std::string key = fmt::format("ablation-{}-s{}", name, seed);
      if (name == "full" && table1 && std::find(p_.seeds.begin(), p_.seeds.end(), seed) != p_.seeds.end()) {
        inputs.eval[key] = inputs.eval.at(fmt::format("nus-self+kitti-self-s{}", seed));
        continue;
      }
      const Variant& v = variant(name);
      const std::string nus = nuscenes_stage(v, seed);
      inputs.eval[key] = evaluate(key, kitti_stage("nus-self+kitti-self-" + name, nus, false, v, seed), false);
    }
  }

  inputs.out_dir = out_.string();
  inputs.points = points_;
  inputs.stages = stages_.state();
  inputs.test_files = test_files_;
  inputs.pretrained = pretrained_;
  inputs.options = o_;
  inputs.num_points = p_.num_points;
  inputs.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  stages_.say("[run ] report");
  json report = write_report(inputs);
  stages_.say(fmt::format("[done] report: {}", (out_ / "report.md").string()));
  return report;
}

}  // namespace

nlohmann::json run_reproduction(const nlohmann::json& profile, const ReproduceOptions& options) {
  if (options.out_dir.empty()) throw core::ConfigError("--out", "an output folder is needed");
  Pipeline pipeline(parse_profile(profile), options);
  return pipeline.run();
}

}  // namespace sceneflow::report
