#include "sceneflow/train/trainer.hpp"

#include <ATen/ATen.h>
#include <ATen/Parallel.h>
#include <fmt/core.h>
#include <fmt/ranges.h>
#include <torch/csrc/autograd/grad_mode.h>
#include <torch/optim/adam.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <sstream>
#include <tuple>

#include "sceneflow/core/error.hpp"
#include "sceneflow/io/atomic_file.hpp"
#include "sceneflow/nn/model_file.hpp"
#include "sceneflow/train/batch_loader.hpp"
#include "sceneflow/train/checkpoint.hpp"
#include "sceneflow/train/distributed.hpp"
#include "sceneflow/train/step_losses.hpp"
#include "sceneflow/train/validation.hpp"

namespace sceneflow::train {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr const char* kCheckpointFile = "checkpoint.pt";
constexpr const char* kLastModelFile = "model-last.pt";
constexpr const char* kBestModelFile = "model-best.pt";
constexpr const char* kConfigFile = "config.json";
constexpr const char* kLogFile = "log.jsonl";

std::vector<std::uint8_t> to_bytes(const std::string& text) { return {text.begin(), text.end()}; }

// The options that decide the network's shape; init_seed and bn_momentum do not.
json structural(const nn::FlowNet3DOptions& options) {
  json j = nn::flownet3d_options_to_json(options);
  j.erase("init_seed");
  j.erase("bn_momentum");
  return j;
}

// Every dotted key where two JSON values differ: a's keys in order, then those only b has; "(value)" for two
// different non-objects at the top.
void collect_differences(const json& a, const json& b, const std::string& prefix, std::vector<std::string>& out) {
  if (a.is_object() && b.is_object()) {
    for (const auto& item : a.items()) {
      const std::string key = prefix.empty() ? item.key() : prefix + "." + item.key();
      if (!b.contains(item.key())) {
        out.push_back(key);
      } else {
        collect_differences(item.value(), b.at(item.key()), key, out);
      }
    }
    for (const auto& item : b.items()) {
      if (!a.contains(item.key())) out.push_back(prefix.empty() ? item.key() : prefix + "." + item.key());
    }
    return;
  }
  if (a != b) out.push_back(prefix.empty() ? "(value)" : prefix);
}

// The first key (dotted) where two JSON values differ, or "" when equal.
std::string first_difference(const json& a, const json& b, const std::string& prefix) {
  std::vector<std::string> keys;
  collect_differences(a, b, prefix, keys);
  return keys.empty() ? "" : keys.front();
}

json value_at(const json& j, const std::string& dotted) {
  const json* node = &j;
  std::stringstream parts(dotted);
  std::string part;
  while (std::getline(parts, part, '.')) {
    if (!node->is_object() || !node->contains(part)) return nullptr;
    node = &node->at(part);
  }
  return *node;
}

// A resumed run may change only what does not alter the sequence of states.
void check_resume_config(const json& stored, const json& given) {
  // The stored config read and written again, so that keys added since it was written compare as defaults.
  json a = train_config_to_json(train_config_from_json(stored)), b = given;
  if (!b.contains("model")) a.erase("model");  // the stored model options stand in for a missing section
  for (json* j : {&a, &b}) {
    for (const char* key : {"steps", "log_every", "val_every", "checkpoint_every", "keep_every"}) {
      (*j)["schedule"].erase(key);
    }
    for (const char* key : {"workers", "cache_size"}) (*j)["data"].erase(key);
  }
  const std::string d = first_difference(a, b, "");
  if (!d.empty()) {
    throw core::ConfigError(d, fmt::format("differs from the checkpoint's config ({} there, {} here); a resumed "
                                           "run may only change schedule.steps/log_every/val_every/"
                                           "checkpoint_every/keep_every and data.workers/cache_size",
                                           value_at(stored, d).dump(), value_at(given, d).dump()));
  }
}

// The options that decide the weights' shapes: structural() less each level's sampling (centre count, neighbour
// count, radius, ball or kNN), which change what a layer sees but none of its weights.
json weight_shapes(const nn::FlowNet3DOptions& options) {
  json j = structural(options);
  for (auto& level : j) {
    if (!level.is_object()) continue;
    for (const char* key : {"npoint", "nsample", "radius", "knn"}) level.erase(key);
  }
  return j;
}

// The --init network rebuilt with the config's sampling options (and a new motion gate where the config has one
// and the file not): every weight and buffer copied by name, the gate new. The file's init_seed is kept, so a
// gate added to the same file starts the same. Shapes that differ otherwise are left for the caller's structural
// check to report.
nn::FlowNet3D rebuilt_for(const nn::FlowNet3D& from, const nn::FlowNet3DOptions& config) {
  nn::FlowNet3DOptions options = config;
  options.init_seed(from->options().init_seed()).bn_momentum(from->options().bn_momentum());
  nn::FlowNet3D rebuilt(options);
  at::NoGradGuard no_grad;
  const auto params = from->named_parameters(true);
  for (auto& p : rebuilt->named_parameters(true)) {
    if (const at::Tensor* source = params.find(p.key())) p.value().copy_(*source);
  }
  const auto buffers = from->named_buffers(true);
  for (auto& b : rebuilt->named_buffers(true)) {
    if (const at::Tensor* source = buffers.find(b.key())) b.value().copy_(*source);
  }
  return rebuilt;
}

bool parameters_finite(const nn::FlowNet3D& model) {
  for (const auto& p : model->parameters()) {
    if (!at::isfinite(p).all().item<bool>()) return false;
  }
  for (const auto& b : model->buffers()) {
    if (b.is_floating_point() && !at::isfinite(b).all().item<bool>()) return false;
  }
  return true;
}

// What every rank of a data-parallel run must agree on before the first step: the effective config, the step
// and the weights it starts from. Compared with rank 0's, so that a rank given another config or model file
// stops with a message instead of silently training something else.
void check_ranks_agree(Communicator& comm, const json& config, const nn::FlowNet3D& model, std::int64_t step) {
  const std::size_t hash = std::hash<std::string>{}(config.dump());
  double weights = 0;
  for (const auto& p : model->parameters()) weights += p.to(at::kDouble).sum().item<double>();
  std::vector<double> mine = {static_cast<double>(hash >> 32), static_cast<double>(hash & 0xffffffffULL),
                              static_cast<double>(step), weights};
  std::vector<double> root = mine;
  comm.broadcast(root, 0);
  if (mine[0] != root[0] || mine[1] != root[1]) {
    throw core::ConfigError("config", fmt::format("rank {} was given another config than rank 0 (every rank must "
                                                  "get the same config, --set overrides and --init)",
                                                  comm.rank()));
  }
  if (mine[2] != root[2] || mine[3] != root[3]) {
    throw core::Error(
        fmt::format("rank {} starts from other weights or another step ({}) than rank 0 ({}); do all "
                    "ranks read the same run folder and --init model?",
                    comm.rank(), static_cast<std::int64_t>(mine[2]), static_cast<std::int64_t>(root[2])));
  }
}

std::string format_duration(double seconds) {
  const auto s = static_cast<long>(std::max(0.0, seconds));
  return s >= 3600 ? fmt::format("{}:{:02d}:{:02d}", s / 3600, (s / 60) % 60, s % 60)
                   : fmt::format("{}:{:02d}", s / 60, s % 60);
}

// log.jsonl: appended record by record; on resume cut back to the checkpoint's step so that records of steps
// that will be run again are not duplicated.
class RunLog {
 public:
  // A disabled log (the ranks other than 0 of a data-parallel run) writes nothing.
  RunLog(std::string path, const std::function<void(const json&)>& observer, bool enabled)
      : path_(std::move(path)), observer_(observer), enabled_(enabled) {}

  // Returns whether the kept records include the checkpoint record of `step` (a kill between writing the
  // checkpoint and logging it leaves it out).
  bool truncate_after(std::int64_t step) {
    if (!enabled_) return true;
    std::ifstream in(path_);
    std::string kept, line;
    bool checkpoint_logged = false;
    while (std::getline(in, line)) {
      const json record = json::parse(line, nullptr, /*allow_exceptions=*/false);
      if (record.is_discarded() || !record.is_object()) continue;  // a line cut by a kill
      const std::int64_t record_step = record.value("step", std::int64_t{0});
      if (record_step > step) continue;
      kept += line + "\n";
      if (record_step == step && record.value("type", std::string()) == "checkpoint") checkpoint_logged = true;
    }
    in.close();
    io::write_file_atomically(path_, to_bytes(kept));
    return checkpoint_logged;
  }

  void write(const json& record) {
    if (!enabled_) return;
    if (!out_.is_open()) {
      out_.open(path_, std::ios::app);
      if (!out_) throw core::FileError(path_, "cannot open the log for appending");
    }
    out_ << record.dump() << '\n';
    out_.flush();
    if (!out_) throw core::FileError(path_, "cannot write the log");
    if (observer_) observer_(record);
  }

 private:
  std::string path_;
  const std::function<void(const json&)>& observer_;
  bool enabled_;
  std::ofstream out_;
};

struct Datasets {
  PairDataset train;
  PairDataset val;
};

Datasets open_datasets(const TrainConfig& c) {
  const bool labels = c.objective.uses_labels();
  Datasets d;
  const PairDataset all = PairDataset::open(c.data.train, labels, "data.train");
  std::tie(d.train, d.val) = all.split(c.data.val_fraction, c.seed);
  if (d.train.empty()) throw core::ConfigError("data.val_fraction", "holds out every training scene");
  if (!c.data.val.empty()) {
    // Explicit validation folders keep their labels (a label-free run can still be monitored by EPE);
    // the best model of a self-supervised run is still chosen by the loss unless best_metric says otherwise.
    d.val.append(PairDataset::open(c.data.val, true, "data.val"));
  }
  if (c.objective.type == ObjectiveType::kSupervised) {
    for (std::int64_t i = 0; i < d.train.size(); ++i) {
      if (!d.train.entry(i).labeled) {
        const auto& e = d.train.entry(i);
        const DataSource& source = c.data.train[static_cast<std::size_t>(e.source)];
        throw core::FileError(source.path, e.second.empty()
                                               ? "its labels are switched off (labels: false), but the "
                                                 "supervised objective needs labeled pairs"
                                               : "holds unlabeled sweep sequences, but the supervised objective "
                                                 "needs labeled pairs");
      }
    }
  }
  if (c.objective.type == ObjectiveType::kMixed && !d.train.any_labeled()) {
    throw core::ConfigError("objective.type", "mixed needs at least one labeled training source");
  }
  if (c.schedule.val_every > 0 && d.val.empty()) {
    throw core::ConfigError("schedule.val_every",
                            "validation is on but there are no validation scenes (set data.val or "
                            "data.val_fraction, or schedule.val_every = 0)");
  }
  return d;
}

// Reads the first pair of every source so that unlabeled files, missing ground labels or unreadable data
// are reported before training starts.
void probe_sources(const PairDataset& dataset, const ExampleSource& source) {
  std::vector<std::int64_t> seen;
  for (std::int64_t i = 0; i < dataset.size(); ++i) {
    const std::int64_t s = dataset.entry(i).source;
    if (std::find(seen.begin(), seen.end(), s) != seen.end()) continue;
    seen.push_back(s);
    source.pair(i);
  }
}

}  // namespace

void check_batch_splits(const TrainConfig& config, int processes) {
  if (processes < 1 || config.schedule.batch_size % processes != 0) {
    throw core::ConfigError("schedule.batch_size",
                            fmt::format("the global batch ({}) must be a multiple of the number of processes ({})",
                                        config.schedule.batch_size, processes));
  }
}

TrainSummary run_training(const json& config_in, const TrainRunOptions& options) {
  if (options.out_dir.empty()) throw core::ConfigError("out", "an output run folder is required");
  Communicator* const comm = options.communicator.get();
  const int world = comm != nullptr ? comm->size() : 1;
  const int rank = comm != nullptr ? comm->rank() : 0;
  const bool root = rank == 0;  // the one rank that writes RUN_DIR
  const fs::path dir(options.out_dir);
  const std::string checkpoint_path = (dir / kCheckpointFile).string();
  std::error_code ec;

  // 1. The effective config.
  json config_json = config_in;
  CheckpointInfo resumed;
  if (options.resume) {
    if (!fs::exists(checkpoint_path, ec)) {
      throw core::FileError(checkpoint_path, "no checkpoint to resume (was the run started in this folder?)");
    }
    resumed = read_checkpoint_info(checkpoint_path);
    if (config_json.is_null()) {
      config_json = resumed.config;
    } else {
      check_resume_config(resumed.config, train_config_to_json(train_config_from_json(config_json)));
    }
    if (!options.init_model.empty()) {
      throw core::ConfigError("init", "a resumed run continues from its checkpoint; drop --init");
    }
  } else if (fs::exists(checkpoint_path, ec)) {
    throw core::FileError(options.out_dir,
                          "already holds a run (checkpoint.pt); use --resume to continue it or choose another --out");
  }
  if (config_json.is_null()) throw core::ConfigError("config", "no config given");
  TrainConfig config = train_config_from_json(config_json);
  const c10::Device device(options.device);
  check_batch_splits(config, world);

  // 2. The model: from --init, the checkpoint's options, or the config.
  nn::FlowNet3D model{nullptr};
  if (!options.init_model.empty()) {
    model = nn::load_model(options.init_model);
    if (config.model) {
      json want = weight_shapes(*config.model), have = weight_shapes(model->options());
      const bool new_gate = config.model->motion_gate() && !model->options().motion_gate();
      if (new_gate) have["motion_gate"] = true;
      const std::string d = first_difference(want, have, "model");
      if (!d.empty()) {
        throw core::FileError(
            options.init_model,
            fmt::format("was built with other options than the config's model section ({}: {} in "
                        "the file, {} in the config)",
                        d, value_at(json{{"model", have}}, d).dump(), value_at(json{{"model", want}}, d).dump()));
      }
      const json file = structural(model->options()), wanted = structural(*config.model);
      std::vector<std::string> changed;
      collect_differences(file, wanted, "model", changed);
      if (!changed.empty()) {
        model = rebuilt_for(model, *config.model);
        std::vector<std::string> sampling;
        for (const std::string& key : changed) {
          if (key == "model.motion_gate") continue;
          sampling.push_back(fmt::format("{} {} -> {}", key, value_at(json{{"model", file}}, key).dump(),
                                         value_at(json{{"model", wanted}}, key).dump()));
        }
        if (root && new_gate) {
          fmt::print(stderr, "{}: a new motion gate is added to its weights (open: sigmoid({}))\n", options.init_model,
                     nn::FlowNet3DImpl::kGateOpenLogit);
        }
        if (root && !sampling.empty()) {
          fmt::print(stderr, "{}: its weights run with the config's sampling: {}\n", options.init_model,
                     fmt::join(sampling, ", "));
        }
      }
      model->set_bn_momentum(config.model->bn_momentum());
    }
    config.model = model->options();
  } else if (options.resume) {
    config.model = resumed.model_options;
    model = nn::FlowNet3D(*config.model);
  } else {
    if (!config.model) config.model = nn::FlowNet3DOptions();
    model = nn::FlowNet3D(*config.model);
    if (config.init.zero_head) {
      at::NoGradGuard no_grad;
      for (auto& p : model->fc2->parameters()) p.zero_();
    }
  }
  if (config.objective.w_gate > 0 && !config.model->motion_gate()) {
    throw core::ConfigError("objective.w_gate", "the model has no motion gate (set model.motion_gate)");
  }
  if (config.schedule.val_gate_threshold > 0 && !config.model->motion_gate()) {
    throw core::ConfigError("schedule.val_gate_threshold", "the model has no motion gate (set model.motion_gate)");
  }
  if (config.model->sa1().npoint() > config.data.num_points) {
    throw core::ConfigError("data.num_points", fmt::format("must be >= the model's sa1.npoint ({}), got {}",
                                                           config.model->sa1().npoint(), config.data.num_points));
  }
  if (config.data.features == data::InputFeatures::kColor && config.model->in_features() != 3) {
    throw core::ConfigError("data.features",
                            fmt::format("color needs a model with in_features 3, got {}", config.model->in_features()));
  }
  model->set_gate_shapes_features(config.objective.gate_shapes_features);
  config_json = train_config_to_json(config);

  // 3. Data, checked before any step.
  const Datasets datasets = open_datasets(config);
  ExampleSource train_source(datasets.train, config.data, config.objective.flip_prob);
  probe_sources(datasets.train, train_source);
  std::unique_ptr<ExampleSource> val_source;
  if (!datasets.val.empty()) {
    // Validation scores patches as the patch protocol draws them: centres uniform over the sweep.
    DataConfig val_data = config.data;
    val_data.patch_moving_share = 0.0;
    val_data.patch_unexplained_share = 0.0;
    val_data.label_warp_share = 0.0;
    val_data.augment = AugmentConfig{};
    val_source = std::make_unique<ExampleSource>(datasets.val, val_data, 0.0);
    probe_sources(datasets.val, *val_source);
  }
  const BestMetric best_metric = resolve_best_metric(config.schedule.best_metric, config.objective,
                                                     !datasets.val.empty() && datasets.val.any_labeled());
  if (best_metric == BestMetric::kEpe && val_source && !datasets.val.any_labeled()) {
    throw core::ConfigError("schedule.best_metric", "epe needs labeled validation pairs");
  }

  // 4. Optimiser and state.
  model->to(device, config.precision == Precision::kFloat64 ? at::kDouble : at::kFloat);
  model->train();
  const auto adam_options = [&config](double lr) {
    return std::make_unique<torch::optim::AdamOptions>(torch::optim::AdamOptions(lr)
                                                           .betas({config.optim.beta1, config.optim.beta2})
                                                           .eps(config.optim.eps)
                                                           .weight_decay(config.optim.weight_decay));
  };
  // One group for the network, and a second one for a motion gate (its own learning-rate scale).
  std::vector<at::Tensor> network_params, gate_params;
  for (const auto& p : model->named_parameters(true)) {
    (p.key().rfind("gate.", 0) == 0 ? gate_params : network_params).push_back(p.value());
  }
  std::vector<torch::optim::OptimizerParamGroup> groups;
  groups.emplace_back(network_params, adam_options(config.optim.lr));
  if (!gate_params.empty()) {
    groups.emplace_back(gate_params, adam_options(config.optim.lr * config.optim.gate_lr_scale));
  }
  torch::optim::Adam adam(groups, *adam_options(config.optim.lr));
  TrainState state;
  if (root) {
    fs::create_directories(dir, ec);
    if (ec) throw core::FileError(options.out_dir, "cannot create the run folder: " + ec.message());
  }
  RunLog log((dir / kLogFile).string(), options.on_record, root);
  if (options.resume) {
    state = load_checkpoint(checkpoint_path, model, adam).state;
    model->to(device);
    if (!log.truncate_after(state.step) && state.step > 0) {
      log.write({{"type", "checkpoint"}, {"step", state.step}, {"path", checkpoint_path}});
    }
  } else if (root) {
    io::write_file_atomically((dir / kLogFile).string(), {});
  }
  if (root) io::write_file_atomically((dir / kConfigFile).string(), to_bytes(config_json.dump(2) + "\n"));
  if (comm != nullptr) check_ranks_agree(*comm, config_json, model, state.step);

  const std::int64_t total = config.schedule.steps;
  const std::int64_t last = options.stop_at_step > 0 ? std::min(total, options.stop_at_step) : total;
  TrainSummary summary;
  summary.config = config_json;
  summary.first_step = state.step + 1;
  summary.last_step = state.step;
  summary.best_step = state.best_step;
  summary.best_value = state.best_value;
  // Data parallel: gradients summed over the ranks during backward, batch norm over the global batch.
  std::unique_ptr<GradientReducer> reducer;
  if (world > 1) reducer = std::make_unique<GradientReducer>(options.communicator, model->parameters());
  json start_record = {{"type", "start"},
                       {"step", state.step},
                       {"steps", total},
                       {"resumed", options.resume},
                       {"train_pairs", datasets.train.size()},
                       {"val_pairs", datasets.val.size()},
                       {"best_metric", to_string(best_metric)},
                       {"threads", at::get_num_threads()},
                       {"processes", world},
                       {"bn_stats", world > 1 && !options.sync_batch_norm ? "per-process" : "global batch"}};
  if (reducer) {
    start_record["gradient_buckets"] = reducer->bucket_count();
    start_record["gradient_mb"] = static_cast<double>(reducer->bytes_per_step()) / 1e6;
  }
  log.write(start_record);
  if (state.step >= last) {
    // A kill between the last checkpoint and its model-last.pt leaves that file stale or missing: write it again
    // from the checkpoint's weights, so that a run resumed at its end always has the model of its checkpoint.
    if (root) nn::save_model(model, (dir / kLastModelFile).string());
    summary.finished = state.step >= total;
    return summary;
  }

  std::int64_t last_checkpoint = options.resume ? state.step : 0;
  const auto fail = [&](std::int64_t step, const std::string& what) {
    const std::string where =
        last_checkpoint > 0 ? fmt::format("the last good checkpoint is {} (step {})", checkpoint_path, last_checkpoint)
                            : fmt::format("no checkpoint was written yet (schedule.checkpoint_every = {})",
                                          config.schedule.checkpoint_every);
    const std::string message = fmt::format("training stopped at step {}: {}; {}", step, what, where);
    log.write({{"type", "error"}, {"step", step}, {"message", message}});
    throw core::Error(message);
  };
  const auto save_state = [&](std::int64_t step) {
    if (!parameters_finite(model)) fail(step, "the weights are not finite; nothing was saved");
    if (root) {
      save_checkpoint(checkpoint_path, model, adam, state, config_json);
      nn::save_model(model, (dir / kLastModelFile).string());
    }
    last_checkpoint = step;
    log.write({{"type", "checkpoint"}, {"step", step}, {"path", checkpoint_path}});
  };

  const std::int64_t shard = config.schedule.batch_size / world;
  BatchLoader loader(train_source, config.objective, config.schedule.batch_size, config.seed, state.step + 1, last,
                     config.data.workers, rank * shard, (rank + 1) * shard);
  const nn::BatchNormSyncScope bn_sync(world > 1 && options.sync_batch_norm ? comm : nullptr);
  const auto sum_over_ranks = [comm](std::vector<double>& v) { comm->sum(v); };
  CommunicationStats interval_comm;
  const auto started = std::chrono::steady_clock::now();
  auto interval_started = started;
  double interval_wait = 0, interval_prepare = 0;
  std::int64_t interval_flipped = 0;
  for (std::int64_t step = state.step + 1; step <= last; ++step) {
    const double wait_before = loader.wait_seconds();
    const Batch batch = loader.next();
    interval_wait += loader.wait_seconds() - wait_before;
    interval_prepare += batch.prepare_seconds;
    for (auto f : batch.flipped) interval_flipped += f;

    const double lr = config.optim.learning_rate(step);
    for (std::size_t g = 0; g < adam.param_groups().size(); ++g) {
      static_cast<torch::optim::AdamOptions&>(adam.param_groups()[g].options())
          .lr(g == 0 ? lr : lr * config.optim.gate_lr_scale);
    }
    adam.zero_grad();
    StepLosses losses = compute_losses(model, batch, config.objective, device);
    if (options.loss_hook) options.loss_hook(step, losses.total);
    // The step's loss terms: in a data-parallel run each rank holds its share, and the sum is the global batch's
    // (so a non-finite term on any rank stops every rank at the same step).
    std::vector<double> values = {losses.total.item<double>(), term_value(losses.supervised), term_value(losses.nn),
                                  term_value(losses.cycle), term_value(losses.gate)};
    if (comm != nullptr) comm->sum(values);
    const double loss_value = values[0];
    const bool has_supervised = config.objective.type == ObjectiveType::kSupervised ||
                                (config.objective.type == ObjectiveType::kMixed && batch.global_labeled);
    const bool has_self_supervised = config.objective.type != ObjectiveType::kSupervised;
    const std::vector<std::tuple<const char*, bool, double>> terms = {
        {"supervised", has_supervised, values[1]},
        {"nn", has_self_supervised, values[2]},
        {"cycle", has_self_supervised, values[3]},
        {"gate", has_supervised && config.objective.w_gate > 0, values[4]}};
    if (!std::isfinite(loss_value)) {
      std::string text;
      for (const auto& [name, present, value] : terms) {
        if (present) text += fmt::format("{}{} {}", text.empty() ? "" : ", ", name, value);
      }
      fail(step, fmt::format("the loss is {}{}", loss_value, text.empty() ? "" : " (" + text + ")"));
    }
    losses.total.backward();
    if (reducer) reducer->finish();
    double grad_sq = 0;
    for (const auto& p : model->parameters()) {
      if (p.grad().defined()) grad_sq += p.grad().to(at::kDouble).pow(2).sum().item<double>();
    }
    const double grad_norm = std::sqrt(grad_sq);
    if (!std::isfinite(grad_norm)) fail(step, fmt::format("the gradient norm is {}", grad_norm));
    if (config.optim.grad_clip > 0 && grad_norm > config.optim.grad_clip) {
      const double scale = config.optim.grad_clip / grad_norm;
      at::NoGradGuard no_grad;
      for (auto& p : model->parameters()) {
        if (p.grad().defined()) p.grad().mul_(scale);
      }
    }
    adam.step();
    state.step = step;

    // Interval sums feed the logged averages; they live in the checkpoint so a resume logs the same numbers.
    const auto accumulate = [&state](const std::string& name, double value) {
      state.interval_sums[name] += value;
      ++state.interval_counts[name];
    };
    accumulate("loss", loss_value);
    accumulate("grad_norm", grad_norm);
    for (const auto& [name, present, value] : terms) {
      if (present) accumulate(name, value);  // e.g. no labeled pair in a mixed batch
    }
    ++state.interval_steps;

    // Logged at multiples of log_every (and the final step) only, so a run stopped and resumed in between
    // logs the same records as an uninterrupted one.
    const bool log_due = step % config.schedule.log_every == 0 || step == total;
    if (log_due) {
      const auto now = std::chrono::steady_clock::now();
      const double elapsed = std::chrono::duration<double>(now - started).count();
      const double interval = std::chrono::duration<double>(now - interval_started).count();
      const double per_step = elapsed / static_cast<double>(step - summary.first_step + 1);
      json record = {{"type", "train"}, {"step", step}, {"steps", total}, {"lr", lr}};
      for (const auto& [name, sum] : state.interval_sums) {
        record[name] = sum / static_cast<double>(state.interval_counts.at(name));
      }
      record["averaged_steps"] = state.interval_steps;
      const auto local_steps =
          static_cast<double>(std::min<std::int64_t>(state.interval_steps, step - summary.first_step + 1));
      record["s_per_step"] = interval / local_steps;
      record["samples_per_s"] =
          local_steps * static_cast<double>(config.schedule.batch_size) / std::max(interval, 1e-9);
      record["data_wait_s"] = interval_wait / local_steps;
      record["data_prepare_s"] = interval_prepare / local_steps;
      record["flipped"] = interval_flipped;
      record["eta_s"] = per_step * static_cast<double>(total - step);
      record["eta"] = format_duration(per_step * static_cast<double>(total - step));
      if (comm != nullptr) {
        // All-reduce volume (gradients, batch-norm statistics, loss terms) and time blocked on it, per step.
        const CommunicationStats& now_comm = comm->stats();
        record["allreduce_mb"] = static_cast<double>(now_comm.bytes - interval_comm.bytes) / 1e6 / local_steps;
        record["allreduce_count"] = static_cast<double>(now_comm.all_reduces - interval_comm.all_reduces) / local_steps;
        record["allreduce_wait_s"] = (now_comm.wait_seconds - interval_comm.wait_seconds) / local_steps;
        interval_comm = now_comm;
      }
      log.write(record);
      state.interval_sums.clear();
      state.interval_counts.clear();
      state.interval_steps = 0;
      interval_started = now;
      interval_wait = interval_prepare = 0;
      interval_flipped = 0;
    }

    if (!parameters_finite(model))
      fail(step, "the weights became non-finite after the update (learning rate too high?)");

    if (val_source && config.schedule.val_every > 0 && (step % config.schedule.val_every == 0 || step == total)) {
      const ValidationResult v =
          comm != nullptr
              ? validate(model, *val_source, config.objective, config.schedule.batch_size, config.data.val_scenes,
                         config.seed, device, config.schedule.val_gate_threshold, rank, world, sum_over_ranks)
              : validate(model, *val_source, config.objective, config.schedule.batch_size, config.data.val_scenes,
                         config.seed, device, config.schedule.val_gate_threshold);
      const double value = v.value(best_metric);
      const bool best = std::isfinite(value) && (state.best_step == 0 || value < state.best_value);
      if (best) {
        state.best_step = step;
        state.best_value = value;
        if (!parameters_finite(model)) fail(step, "the weights are not finite; nothing was saved");
        if (root) nn::save_model(model, (dir / kBestModelFile).string());
      }
      json record = v.to_json();
      record["type"] = "val";
      record["step"] = step;
      record["metric"] = to_string(best_metric);
      record["value"] = value;
      record["best"] = best;
      log.write(record);
    }
    if (step % config.schedule.checkpoint_every == 0 || step == last) save_state(step);
    if (root && config.schedule.keep_every > 0 && step % config.schedule.keep_every == 0) {
      nn::save_model(model, (dir / fmt::format("model-{}.pt", step)).string());
    }
    summary.last_step = step;
  }
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  summary.finished = summary.last_step >= total;
  summary.best_step = state.best_step;
  summary.best_value = state.best_value;
  summary.seconds_per_step = elapsed / static_cast<double>(summary.last_step - summary.first_step + 1);
  summary.data_wait_seconds = loader.wait_seconds();
  log.write({{"type", "end"},
             {"step", summary.last_step},
             {"finished", summary.finished},
             {"best_step", state.best_step},
             {"s_per_step", summary.seconds_per_step},
             {"data_wait_s", summary.data_wait_seconds}});
  return summary;
}

}  // namespace sceneflow::train
