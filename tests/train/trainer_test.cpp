#include "sceneflow/train/trainer.hpp"

#include <ATen/ATen.h>
#include <gtest/gtest.h>
#include <torch/optim/adam.h>

#include <fstream>

#include "sceneflow/core/error.hpp"
#include "sceneflow/nn/model_file.hpp"
#include "sceneflow/train/checkpoint.hpp"
#include "train_fixtures.hpp"

namespace sceneflow::train {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

std::vector<json> read_log(const std::string& run, const std::string& type) {
  std::vector<json> out;
  std::ifstream in(fs::path(run) / "log.jsonl");
  std::string line;
  while (std::getline(in, line)) {
    const json r = json::parse(line);
    if (r.value("type", "") == type) out.push_back(r);
  }
  return out;
}

std::vector<at::Tensor> weights(const std::string& model_file) {
  std::vector<at::Tensor> out;
  nn::FlowNet3D model = nn::load_model(model_file);
  for (const auto& p : model->parameters()) out.push_back(p.detach().clone());
  for (const auto& b : model->buffers()) out.push_back(b.detach().clone());
  return out;
}

TrainRunOptions run_options(const std::string& out) {
  TrainRunOptions o;
  o.out_dir = out;
  return o;
}

std::string error_of(const json& config, const TrainRunOptions& options) {
  try {
    run_training(config, options);
  } catch (const core::Error& e) {
    return e.what();
  }
  return "<no error>";
}

TEST(Trainer, ResumedRunReproducesTheUninterruptedRunBitForBit) {
  const test::TempDir dir("resume");
  test::write_sequences(dir.path() / "seqs", 2, 4, 80, 11);
  const json config = test::small_config(dir.str("seqs"), "self_supervised");

  run_training(config, run_options(dir.str("straight")));

  TrainRunOptions first = run_options(dir.str("split"));
  first.stop_at_step = 3;
  const TrainSummary a = run_training(config, first);
  EXPECT_EQ(a.last_step, 3);
  EXPECT_FALSE(a.finished);
  TrainRunOptions second = run_options(dir.str("split"));
  second.resume = true;
  const TrainSummary b = run_training(json(), second);
  EXPECT_EQ(b.first_step, 4);
  EXPECT_TRUE(b.finished);

  const auto straight = read_log(dir.str("straight"), "train");
  const auto split = read_log(dir.str("split"), "train");
  ASSERT_EQ(straight.size(), 6u);
  ASSERT_EQ(split.size(), 6u);
  for (std::size_t i = 0; i < straight.size(); ++i) {
    for (const char* key : {"step", "loss", "nn", "cycle", "grad_norm", "lr", "flipped"}) {
      EXPECT_EQ(straight[i].at(key), split[i].at(key)) << key << " at record " << i;
    }
  }
  const auto w1 = weights(dir.str("straight") + "/model-last.pt");
  const auto w2 = weights(dir.str("split") + "/model-last.pt");
  ASSERT_EQ(w1.size(), w2.size());
  for (std::size_t i = 0; i < w1.size(); ++i) EXPECT_TRUE(at::equal(w1[i], w2[i])) << "tensor " << i;
}

TEST(Trainer, KeepEverySavesTheModelOfThoseStepsAndAResumeMayChangeIt) {
  const test::TempDir dir("keep_every");
  test::write_sequences(dir.path() / "seqs", 2, 4, 80, 12);
  json config = test::small_config(dir.str("seqs"), "self_supervised");
  config["schedule"]["keep_every"] = 2;
  TrainRunOptions first = run_options(dir.str("run"));
  first.stop_at_step = 3;
  run_training(config, first);
  EXPECT_TRUE(fs::exists(dir.path() / "run" / "model-2.pt"));
  EXPECT_FALSE(fs::exists(dir.path() / "run" / "model-1.pt"));
  EXPECT_FALSE(fs::exists(dir.path() / "run" / "model-3.pt"));
  TrainRunOptions second = run_options(dir.str("run"));
  second.resume = true;
  json resumed = config;
  resumed["schedule"]["keep_every"] = 3;
  run_training(resumed, second);
  EXPECT_TRUE(fs::exists(dir.path() / "run" / "model-6.pt"));
  EXPECT_FALSE(fs::exists(dir.path() / "run" / "model-4.pt"));
  // The kept model of the last step is the run's last model.
  const auto last = weights(dir.str("run") + "/model-last.pt");
  const auto kept = weights(dir.str("run") + "/model-6.pt");
  ASSERT_EQ(last.size(), kept.size());
  for (std::size_t i = 0; i < last.size(); ++i) EXPECT_TRUE(at::equal(last[i], kept[i])) << "tensor " << i;
}

TEST(Trainer, ARunKilledBeforeItLoggedItsCheckpointLogsItWhenResumed) {
  const test::TempDir dir("resume_unlogged");
  test::write_sequences(dir.path() / "seqs", 2, 4, 80, 12);
  json config = test::small_config(dir.str("seqs"), "self_supervised");
  config["schedule"]["checkpoint_every"] = 3;
  run_training(config, run_options(dir.str("straight")));

  TrainRunOptions first = run_options(dir.str("split"));
  first.stop_at_step = 3;
  run_training(config, first);
  // The kill came after checkpoint.pt of step 3 was renamed into place and before the log said so.
  const fs::path log_path = dir.path() / "split" / "log.jsonl";
  std::ifstream in(log_path);
  std::string kept, line;
  while (std::getline(in, line)) {
    if (json::parse(line).value("type", "") != "checkpoint") kept += line + "\n";
  }
  in.close();
  std::ofstream(log_path, std::ios::trunc) << kept;
  ASSERT_TRUE(read_log(dir.str("split"), "checkpoint").empty());
  TrainRunOptions second = run_options(dir.str("split"));
  second.resume = true;
  run_training(json(), second);

  std::vector<std::int64_t> straight, split;
  for (const json& r : read_log(dir.str("straight"), "checkpoint")) straight.push_back(r.at("step"));
  for (const json& r : read_log(dir.str("split"), "checkpoint")) split.push_back(r.at("step"));
  EXPECT_EQ(split, straight);
  EXPECT_EQ(straight, (std::vector<std::int64_t>{3, 6}));
}

TEST(Trainer, SelfSupervisedLossesDoNotDependOnTheStoredGroundTruth) {
  // Two datasets with identical frames whose stored flow differs by a factor 1000: a self-supervised run
  // that could see the flow anywhere would log different numbers.
  const test::TempDir dir("unreachable");
  test::write_pairs(dir.path() / "a", 3, 80, 21, 1.0f);
  test::write_pairs(dir.path() / "b", 3, 80, 21, 1000.0f);
  json config_a = test::small_config(dir.str("a"), "self_supervised");
  json config_b = test::small_config(dir.str("b"), "self_supervised");
  config_a["schedule"]["steps"] = config_b["schedule"]["steps"] = 3;
  run_training(config_a, run_options(dir.str("run_a")));
  run_training(config_b, run_options(dir.str("run_b")));
  const auto la = read_log(dir.str("run_a"), "train");
  const auto lb = read_log(dir.str("run_b"), "train");
  ASSERT_EQ(la.size(), 3u);
  for (std::size_t i = 0; i < la.size(); ++i) {
    EXPECT_EQ(la[i].at("loss"), lb[i].at("loss"));
    EXPECT_FALSE(la[i].contains("supervised"));
  }
  // The same data trained with supervision does read the flow.
  json supervised = test::small_config(dir.str("b"), "supervised");
  supervised["schedule"]["steps"] = 1;
  run_training(supervised, run_options(dir.str("run_sup")));
  EXPECT_GT(read_log(dir.str("run_sup"), "train").at(0).at("supervised").get<double>(), 1e3);
}

TEST(Trainer, SequencesAreTrainedFromSweepsAloneNeverTheirGroundTruthFolder) {
  const test::TempDir dir("poisoned");
  test::write_sequences(dir.path() / "seqs", 2, 3, 80, 31, /*poisoned_truth=*/true);
  json config = test::small_config(dir.str("seqs"), "self_supervised");
  config["schedule"]["steps"] = 2;
  const TrainSummary s = run_training(config, run_options(dir.str("run")));
  EXPECT_TRUE(s.finished);
  EXPECT_EQ(read_log(dir.str("run"), "start").at(0).at("train_pairs"), 4);
}

TEST(Trainer, NonFiniteLossStopsTheRunAndKeepsTheLastGoodCheckpoint) {
  const test::TempDir dir("nan");
  test::write_sequences(dir.path() / "seqs", 1, 4, 80, 41);
  TrainRunOptions options = run_options(dir.str("run"));
  options.loss_hook = [](std::int64_t step, at::Tensor& loss) {
    if (step == 3) loss = loss * std::numeric_limits<float>::quiet_NaN();
  };
  const std::string message = error_of(test::small_config(dir.str("seqs"), "self_supervised"), options);
  EXPECT_EQ(message.rfind("training stopped at step 3: the loss is nan", 0), 0u) << message;
  EXPECT_NE(message.find("the last good checkpoint is " + dir.str("run") + "/checkpoint.pt (step 2)"),
            std::string::npos)
      << message;
  const CheckpointInfo info = read_checkpoint_info(dir.str("run") + "/checkpoint.pt");
  EXPECT_EQ(info.state.step, 2);
  // model-last.pt is the checkpoint's model, loadable and finite.
  for (const auto& t : weights(dir.str("run") + "/model-last.pt")) EXPECT_TRUE(at::isfinite(t).all().item<bool>());
  EXPECT_EQ(read_log(dir.str("run"), "error").size(), 1u);
}

TEST(Trainer, ExplodingLearningRateIsCaughtBeforeABadCheckpointIsWritten) {
  const test::TempDir dir("explode");
  test::write_sequences(dir.path() / "seqs", 1, 4, 80, 51);
  json config = test::small_config(dir.str("seqs"), "self_supervised");
  config["optim"]["lr"] = 1e30;
  config["schedule"]["checkpoint_every"] = 1;
  const std::string message = error_of(config, run_options(dir.str("run")));
  EXPECT_EQ(message.rfind("training stopped at step ", 0), 0u) << message;
  const CheckpointInfo info = read_checkpoint_info(dir.str("run") + "/checkpoint.pt");
  // Whatever was saved is finite; the failing step never reached the checkpoint.
  for (const auto& t : weights(dir.str("run") + "/model-last.pt")) EXPECT_TRUE(at::isfinite(t).all().item<bool>());
  EXPECT_LT(info.state.step, std::stoll(message.substr(std::string("training stopped at step ").size())));
}

TEST(Trainer, ValidationKeepsTheBestModelAndLogsLabelFreeLosses) {
  const test::TempDir dir("val");
  test::write_sequences(dir.path() / "seqs", 3, 3, 80, 61);
  json config = test::small_config(dir.str("seqs"), "self_supervised");
  config["data"]["val_fraction"] = 0.3;
  config["schedule"]["val_every"] = 2;
  config["schedule"]["steps"] = 4;
  const TrainSummary s = run_training(config, run_options(dir.str("run")));
  const auto val = read_log(dir.str("run"), "val");
  ASSERT_EQ(val.size(), 2u);
  EXPECT_EQ(val[0].at("pairs"), 2);  // one held-out sequence of 3 sweeps
  EXPECT_TRUE(val[0].contains("nn") && val[0].contains("cycle"));
  EXPECT_FALSE(val[0].contains("epe"));
  EXPECT_EQ(val[0].at("metric"), "loss");
  EXPECT_TRUE(fs::exists(dir.path() / "run" / "model-best.pt"));
  EXPECT_GE(s.best_step, 2);
  EXPECT_EQ(read_log(dir.str("run"), "start").at(0).at("train_pairs"), 4);
}

TEST(Trainer, SupervisedValidationReportsTheMetricsOnLabeledScenes) {
  const test::TempDir dir("supval");
  test::write_pairs(dir.path() / "train", 3, 80, 71);
  test::write_pairs(dir.path() / "val", 2, 80, 81);
  json config = test::small_config(dir.str("train"), "supervised");
  config["data"]["val"] = dir.str("val");
  config["schedule"]["val_every"] = 2;
  config["schedule"]["steps"] = 2;
  run_training(config, run_options(dir.str("run")));
  const auto val = read_log(dir.str("run"), "val");
  ASSERT_EQ(val.size(), 1u);
  EXPECT_EQ(val[0].at("metric"), "epe");
  EXPECT_GT(val[0].at("epe").get<double>(), 0.0);
  EXPECT_GT(val[0].at("zero_epe").get<double>(), 0.0);  // the validation flow is not zero
  EXPECT_EQ(val[0].at("value"), val[0].at("epe"));
}

TEST(Trainer, MixedObjectiveAddsTheSupervisedTermForLabeledPairsOnly) {
  const test::TempDir dir("mixed");
  test::write_pairs(dir.path() / "labeled", 2, 80, 121);
  test::write_sequences(dir.path() / "seqs", 1, 3, 80, 122);
  json config = test::small_config(dir.str("labeled"), "mixed");
  config["data"]["train"] = json::array({dir.str("labeled"), dir.str("seqs")});
  config["objective"]["flip_prob"] = 1.0;
  config["schedule"]["steps"] = 2;
  run_training(config, run_options(dir.str("run")));
  const auto log = read_log(dir.str("run"), "train");
  ASSERT_EQ(log.size(), 2u);
  int with_supervised = 0;
  for (const auto& r : log) {
    ASSERT_TRUE(r.contains("nn") && r.contains("cycle"));
    const double supervised = r.value("supervised", 0.0);
    with_supervised += r.contains("supervised") ? 1 : 0;
    EXPECT_NEAR(r.at("loss").get<double>(), supervised + r.at("nn").get<double>() + r.at("cycle").get<double>(), 1e-5);
  }
  EXPECT_GE(with_supervised, 1);
  // Four pairs (2 labeled, 2 unlabeled) in two batches of two, flip probability 1: exactly the unlabeled flip.
  EXPECT_EQ(log[0].at("flipped").get<int>() + log[1].at("flipped").get<int>(), 2);
  // Without any labeled source the mixed objective is refused.
  json unlabeled = test::small_config(dir.str("seqs"), "mixed");
  EXPECT_EQ(error_of(unlabeled, run_options(dir.str("run2"))).rfind("objective.type: mixed needs", 0), 0u);
}

TEST(Trainer, StageInitialisationStartsFromTheGivenModel) {
  const test::TempDir dir("init");
  test::write_sequences(dir.path() / "seqs", 1, 3, 80, 91);
  nn::FlowNet3D pretrained(test::small_options().init_seed(77));
  nn::save_model(pretrained, dir.str("pre.pt"));
  json config = test::small_config(dir.str("seqs"), "self_supervised");
  config.erase("model");          // taken from the --init file
  config["optim"]["lr"] = 1e-12;  // the weights barely move: they must be the pre-trained ones
  config["schedule"]["steps"] = 1;
  TrainRunOptions options = run_options(dir.str("run"));
  options.init_model = dir.str("pre.pt");
  const TrainSummary s = run_training(config, options);
  EXPECT_EQ(s.config["model"]["init_seed"], 77);
  const auto after = weights(dir.str("run") + "/model-last.pt");
  const auto before = weights(dir.str("pre.pt"));
  EXPECT_TRUE(at::allclose(after[0], before[0], 0, 1e-6));
}

// Every weight of `trained` outside its motion gate equals `pretrained`'s, and every pre-trained weight is there.
void expect_pretrained_weights(const nn::FlowNet3D& trained, const nn::FlowNet3D& pretrained) {
  const auto before = pretrained->named_parameters(true);
  std::size_t copied = 0;
  for (const auto& p : trained->named_parameters(true)) {
    if (p.key().rfind("gate.", 0) == 0) continue;
    ASSERT_NE(before.find(p.key()), nullptr) << p.key();
    EXPECT_TRUE(at::allclose(p.value(), before[p.key()], 0, 1e-6)) << p.key();
    ++copied;
  }
  EXPECT_EQ(copied, pretrained->parameters().size());
}

TEST(Trainer, AnInitModelRunsWithTheConfigsSamplingAndKeepsEveryWeight) {
  const test::TempDir dir("resample");
  test::write_pairs(dir.path() / "pairs", 4, 80, 131);
  nn::FlowNet3D pretrained(test::small_options().init_seed(79));
  nn::save_model(pretrained, dir.str("pre.pt"));
  json config = test::small_config(dir.str("pairs"), "supervised");
  json model = nn::flownet3d_options_to_json(test::small_options().init_seed(79).motion_gate(true));
  const std::int64_t npoint = model["sa2"]["npoint"].get<std::int64_t>() / 2;
  model["sa2"]["npoint"] = npoint;
  model["sa2"]["knn"] = true;
  model["flow_embedding"]["radius"] = 2.5 * model["flow_embedding"]["radius"].get<double>();
  config["model"] = model;
  config["optim"]["lr"] = 1e-12;  // the weights barely move: they must be the pre-trained ones
  config["schedule"]["steps"] = 1;
  TrainRunOptions options = run_options(dir.str("run"));
  options.init_model = dir.str("pre.pt");
  run_training(config, options);

  nn::FlowNet3D trained = nn::load_model(dir.str("run") + "/model-last.pt");
  EXPECT_EQ(trained->options().sa2().npoint(), npoint);
  EXPECT_TRUE(trained->options().sa2().knn());
  EXPECT_DOUBLE_EQ(trained->options().flow_embedding().radius(), model["flow_embedding"]["radius"].get<double>());
  EXPECT_TRUE(trained->options().motion_gate());
  expect_pretrained_weights(trained, pretrained);

  // A width is not sampling: still refused, naming the first difference.
  json wider = config;
  wider["model"]["sa2"]["mlp"][0] = wider["model"]["sa2"]["mlp"][0].get<int>() + 1;
  TrainRunOptions wider_run = run_options(dir.str("wider"));
  wider_run.init_model = dir.str("pre.pt");
  const std::string refused = dir.str("pre.pt") + ": was built with other options than the config's model section";
  EXPECT_EQ(error_of(wider, wider_run).rfind(refused + " (model.sa2.mlp: ", 0), 0u) << error_of(wider, wider_run);
}

// A supervised run on `pairs` whose config adds a motion gate (gate term weight `w_gate`) to an ungated network
// saved as dir/pre.pt, at a learning rate of 1e-12: the weights barely move. Returns the config; `pretrained`
// gets the saved network.
json gate_added_config(const test::TempDir& dir, const std::string& pairs, std::uint64_t seed, double w_gate,
                       nn::FlowNet3D& pretrained) {
  pretrained = nn::FlowNet3D(test::small_options().init_seed(seed));
  nn::save_model(pretrained, dir.str("pre.pt"));
  json config = test::small_config(pairs, "supervised");
  config["model"] = nn::flownet3d_options_to_json(test::small_options().init_seed(seed).motion_gate(true));
  config["objective"]["w_gate"] = w_gate;
  config["optim"]["lr"] = 1e-12;
  return config;
}

TEST(Trainer, AMotionGateAddedToAPreTrainedModelKeepsItsWeightsAndTrainsOnTheGateTerm) {
  const test::TempDir dir("gate");
  test::write_pairs(dir.path() / "pairs", 4, 80, 121);
  nn::FlowNet3D pretrained{nullptr};
  json config = gate_added_config(dir, dir.str("pairs"), 78, 0.5, pretrained);  // must keep pre-trained weights
  config["schedule"]["steps"] = 2;
  TrainRunOptions options = run_options(dir.str("run"));
  options.init_model = dir.str("pre.pt");
  run_training(config, options);

  nn::FlowNet3D trained = nn::load_model(dir.str("run") + "/model-last.pt");
  ASSERT_TRUE(trained->options().motion_gate());
  expect_pretrained_weights(trained, pretrained);
  for (const auto& p : trained->named_parameters(true)) {
    if (p.key().rfind("gate.", 0) != 0) continue;
    EXPECT_NEAR(p.value().abs().max().item<double>(), p.key() == "gate.conv0_bias" ? 3.0 : 0.0, 1e-6) << p.key();
  }
  const auto before = pretrained->named_parameters(true);
  // The gate term is logged and is part of the loss: supervised + 0.5 · gate.
  const auto log = read_log(dir.str("run"), "train");
  ASSERT_EQ(log.size(), 2u);
  for (const auto& r : log) {
    ASSERT_TRUE(r.contains("gate"));
    EXPECT_GT(r.at("gate").get<double>(), 0.0);
    EXPECT_NEAR(r.at("loss").get<double>(), r.at("supervised").get<double>() + 0.5 * r.at("gate").get<double>(), 1e-5);
  }

  // The gate has its own learning rate, optim.gate_lr_scale times the network's. Adam's first steps move every
  // parameter by about its learning rate: the gate's bias by ~2 · 1e-2 in two steps, no other weight by more
  // than ~2 · 1e-3.
  json scaled = config;
  scaled["optim"]["lr"] = 1e-3;
  scaled["optim"]["gate_lr_scale"] = 10.0;
  run_training(scaled, [&] {
    TrainRunOptions o = run_options(dir.str("scaled"));
    o.init_model = dir.str("pre.pt");
    return o;
  }());
  nn::FlowNet3D moved = nn::load_model(dir.str("scaled") + "/model-last.pt");
  EXPECT_GT(std::abs(moved->gate->bias(0).item<double>() - 3.0), 0.015);
  double network_step = 0;
  for (const auto& p : moved->named_parameters(true)) {
    if (p.key().rfind("gate.", 0) != 0) {
      network_step = std::max(network_step, (p.value() - before[p.key()]).abs().max().item<double>());
    }
  }
  EXPECT_GT(network_step, 1e-4);
  EXPECT_LT(network_step, 2.2e-3);

  // A gate term without a gate, or without labels, is refused before any step.
  json no_gate = test::small_config(dir.str("pairs"), "supervised");
  no_gate["objective"]["w_gate"] = 1.0;
  EXPECT_EQ(error_of(no_gate, run_options(dir.str("r2"))),
            "objective.w_gate: the model has no motion gate (set model.motion_gate)");
  json unlabeled = test::small_config(dir.str("pairs"), "self_supervised");
  unlabeled["objective"]["w_gate"] = 1.0;
  EXPECT_EQ(error_of(unlabeled, run_options(dir.str("r3"))),
            "objective.w_gate: the gate term needs labels: use a supervised or mixed objective");
}

TEST(Trainer, AValidationGateThresholdScoresTheFlowUnderTheHardGateAndKeepsTheSoftOneBeside) {
  const test::TempDir dir("valgate");
  test::write_pairs(dir.path() / "train", 3, 80, 131);
  test::write_pairs(dir.path() / "val", 2, 80, 141);
  // A gate added to a trained network starts open and uniform: sigmoid(3) = 0.953 at every point, and at a
  // learning rate of 1e-12 it stays so.
  nn::FlowNet3D pretrained{nullptr};
  json config = gate_added_config(dir, dir.str("train"), 79, 1.0, pretrained);
  config["data"]["val"] = dir.str("val");
  config["schedule"]["val_every"] = 2;
  config["schedule"]["steps"] = 2;
  const auto validation_at = [&](double threshold, const std::string& run) {
    json c = config;
    c["schedule"]["val_gate_threshold"] = threshold;
    TrainRunOptions o = run_options(dir.str(run));
    o.init_model = dir.str("pre.pt");
    run_training(c, o);
    const auto val = read_log(dir.str(run), "val");
    EXPECT_EQ(val.size(), 1u);
    return val.at(0);
  };
  // Below every gate the hard gate keeps every point's flow: the soft gate's errors exactly.
  const json open = validation_at(0.9, "open");
  EXPECT_EQ(open.at("gate_threshold").get<double>(), 0.9);
  EXPECT_GT(open.at("epe").get<double>(), 0.0);
  EXPECT_DOUBLE_EQ(open.at("epe").get<double>(), open.at("epe_soft").get<double>());
  // Above every gate it zeroes every point: zero flow's errors, and the best model is picked by them.
  const json closed = validation_at(0.99, "closed");
  EXPECT_DOUBLE_EQ(closed.at("epe").get<double>(), closed.at("zero_epe").get<double>());
  EXPECT_DOUBLE_EQ(closed.at("epe_soft").get<double>(), open.at("epe_soft").get<double>());
  EXPECT_NE(closed.at("epe").get<double>(), closed.at("epe_soft").get<double>());
  EXPECT_EQ(closed.at("value"), closed.at("epe"));
  // Without a threshold nothing changes in the log.
  const json soft = validation_at(0.0, "soft");
  EXPECT_FALSE(soft.contains("epe_soft"));
  EXPECT_DOUBLE_EQ(soft.at("epe").get<double>(), open.at("epe_soft").get<double>());

  json no_gate = test::small_config(dir.str("train"), "supervised");
  no_gate["data"]["val"] = dir.str("val");
  no_gate["schedule"]["val_gate_threshold"] = 0.5;
  EXPECT_EQ(error_of(no_gate, run_options(dir.str("r2"))),
            "schedule.val_gate_threshold: the model has no motion gate (set model.motion_gate)");
}

TEST(Trainer, ProblemsAreReportedBeforeAnyStepNamingThePathOrKey) {
  const test::TempDir dir("preflight");
  test::write_sequences(dir.path() / "seqs", 1, 3, 80, 101);
  test::write_pairs(dir.path() / "pairs", 1, 80, 102);
  fs::create_directories(dir.path() / "empty");

  json config = test::small_config(dir.str("missing"), "self_supervised");
  EXPECT_EQ(error_of(config, run_options(dir.str("r1"))), dir.str("missing") + ": no such folder");
  config = test::small_config(dir.str("empty"), "self_supervised");
  EXPECT_EQ(error_of(config, run_options(dir.str("r2"))).rfind(dir.str("empty") + ": holds no sweeps", 0), 0u);
  config = test::small_config(dir.str("seqs"), "supervised");
  EXPECT_EQ(error_of(config, run_options(dir.str("r3"))),
            dir.str("seqs") + ": holds unlabeled sweep sequences, but the supervised objective needs labeled pairs");
  config = test::small_config(dir.str("seqs"), "self_supervised");
  config["optim"]["lr"] = 0;
  EXPECT_EQ(error_of(config, run_options(dir.str("r4"))).rfind("optim.lr: must be a finite number > 0", 0), 0u);

  nn::FlowNet3D other(test::small_options().fc(8));
  nn::save_model(other, dir.str("other.pt"));
  config = test::small_config(dir.str("seqs"), "self_supervised");
  TrainRunOptions with_init = run_options(dir.str("r5"));
  with_init.init_model = dir.str("other.pt");
  EXPECT_EQ(error_of(config, with_init),
            dir.str("other.pt") +
                ": was built with other options than the config's model section (model.fc: 8 in "
                "the file, 16 in the config)");

  config = test::small_config(dir.str("pairs"), "self_supervised");
  config["data"]["ground"] = "labels";
  config["schedule"]["val_every"] = 5;
  EXPECT_EQ(error_of(config, run_options(dir.str("r6"))).rfind("schedule.val_every: validation is on", 0), 0u);

  for (const char* run : {"r1", "r2", "r3", "r4", "r5", "r6"}) {
    EXPECT_FALSE(fs::exists(dir.path() / run / "checkpoint.pt")) << run;
    EXPECT_FALSE(fs::exists(dir.path() / run / "log.jsonl")) << run;
  }
}

TEST(Trainer, RefusesToOverwriteARunAndToResumeWithAnotherConfig) {
  const test::TempDir dir("overwrite");
  test::write_sequences(dir.path() / "seqs", 1, 3, 80, 111);
  json config = test::small_config(dir.str("seqs"), "self_supervised");
  config["schedule"]["steps"] = 2;
  run_training(config, run_options(dir.str("run")));
  EXPECT_EQ(error_of(config, run_options(dir.str("run"))).rfind(dir.str("run") + ": already holds a run", 0), 0u);
  TrainRunOptions resume = run_options(dir.str("run"));
  resume.resume = true;
  json changed = config;
  changed["optim"]["lr"] = 5e-4;
  EXPECT_EQ(error_of(changed, resume).rfind("optim.lr: differs from the checkpoint's config", 0), 0u)
      << error_of(changed, resume);
  json longer = config;
  longer["schedule"]["steps"] = 3;
  const TrainSummary s = run_training(longer, resume);
  EXPECT_EQ(s.first_step, 3);
  EXPECT_EQ(s.last_step, 3);
}

}  // namespace
}  // namespace sceneflow::train
