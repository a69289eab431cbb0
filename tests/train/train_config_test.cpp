#include "sceneflow/train/train_config.hpp"

#include <gtest/gtest.h>

#include "sceneflow/core/error.hpp"

namespace sceneflow::train {
namespace {

using nlohmann::json;

json minimal() { return {{"data", {{"train", "/data/nuscenes-like/train"}}}}; }

std::string error_of(const json& j) {
  try {
    train_config_from_json(j);
  } catch (const core::ConfigError& e) {
    return e.what();
  }
  return "<no error>";
}

TEST(TrainConfig, DefaultsAreThePapers) {
  const TrainConfig c = train_config_from_json(minimal());
  EXPECT_EQ(c.data.num_points, 2048);
  EXPECT_EQ(c.schedule.batch_size, 8);
  EXPECT_DOUBLE_EQ(c.optim.lr, 1e-4);
  EXPECT_DOUBLE_EQ(c.optim.beta1, 0.9);
  EXPECT_DOUBLE_EQ(c.optim.beta2, 0.999);
  EXPECT_DOUBLE_EQ(c.optim.eps, 1e-8);
  EXPECT_EQ(c.objective.type, ObjectiveType::kSelfSupervised);
  EXPECT_DOUBLE_EQ(c.objective.self_supervised.lambda, 0.5);
  EXPECT_DOUBLE_EQ(c.objective.self_supervised.w_nn, 1.0);
  EXPECT_DOUBLE_EQ(c.objective.self_supervised.w_cycle, 1.0);
  EXPECT_DOUBLE_EQ(c.objective.flip_prob, 0.5);
  EXPECT_FALSE(c.model.has_value());
  ASSERT_EQ(c.data.train.size(), 1u);
  EXPECT_EQ(c.data.train[0].path, "/data/nuscenes-like/train");
}

TEST(TrainConfig, RoundTripsThroughJson) {
  json j = minimal();
  j["objective"] = {{"type", "mixed"}, {"lambda", 0.75}, {"w_supervised", 2.0}};
  j["data"]["sampling"] = "fps";
  j["data"]["window_pairing"] = "matched";
  j["data"]["ground"] = "ransac";
  j["data"]["features"] = "color";
  j["data"]["val"] = json::array({{{"path", "/v"}, {"labels", false}, {"kind", "pairs"}}});
  j["optim"] = {{"lr", 3e-4}, {"lr_decay", 0.5}, {"lr_decay_every", 100}, {"grad_clip", 10.0}};
  j["schedule"] = {{"steps", 77}, {"best_metric", "loss"}, {"val_gate_threshold", 0.5}};
  j["model"] = nn::flownet3d_options_to_json(nn::FlowNet3DOptions().fc(64));
  j["seed"] = 9;
  const json once = train_config_to_json(train_config_from_json(j));
  EXPECT_EQ(train_config_to_json(train_config_from_json(once)), once);
  EXPECT_EQ(once["objective"]["type"], "mixed");
  EXPECT_EQ(once["data"]["window_pairing"], "matched");
  EXPECT_EQ(once["data"]["features"], "color");
  EXPECT_EQ(once["data"]["val"][0]["labels"], false);
  EXPECT_EQ(once["schedule"]["steps"], 77);
  EXPECT_EQ(once["schedule"]["val_gate_threshold"], 0.5);
  EXPECT_EQ(once["model"]["fc"], 64);
}

TEST(TrainConfig, SweepRangesAugmentationAndTheIcpVoxelRoundTripAndAreChecked) {
  json j = minimal();
  j["data"]["train"] = json::array({{{"path", "/drive"}, {"kind", "sequences"}, {"stride", 2},
                                      {"first_sweep", 3}, {"last_sweep", 40}}});
  j["data"]["ego_motion"] = "icp";
  j["data"]["icp_voxel"] = 0.3;
  j["data"]["augment"] = {{"rotate_z_deg", 180.0}, {"mirror_prob", 0.5}, {"scale", {0.95, 1.05}}};
  const TrainConfig c = train_config_from_json(j);
  EXPECT_EQ(c.data.train[0].first_sweep, 3);
  EXPECT_EQ(c.data.train[0].last_sweep, 40);
  EXPECT_DOUBLE_EQ(c.data.icp_voxel, 0.3);
  EXPECT_DOUBLE_EQ(c.data.augment.rotate_z_deg, 180.0);
  EXPECT_DOUBLE_EQ(c.data.augment.scale_max, 1.05);
  EXPECT_TRUE(c.data.augment.enabled());
  EXPECT_FALSE(AugmentConfig{}.enabled());
  const json once = train_config_to_json(c);
  EXPECT_EQ(train_config_to_json(train_config_from_json(once)), once);
  EXPECT_EQ(once["data"]["train"][0]["first_sweep"], 3);

  json bad = j;
  bad["data"]["augment"]["rotate_z_deg"] = 200.0;
  EXPECT_EQ(error_of(bad).rfind("data.augment.rotate_z_deg: must lie in [0, 180]", 0), 0u) << error_of(bad);
  bad = j;
  bad["data"]["augment"]["scale"] = {1.1, 0.9};
  EXPECT_EQ(error_of(bad).rfind("data.augment.scale: must be [min, max]", 0), 0u) << error_of(bad);
  bad["data"]["augment"]["scale"] = "big";
  EXPECT_EQ(error_of(bad).rfind("data.augment.scale:", 0), 0u) << error_of(bad);
  bad = j;
  bad["data"]["augment"]["shear"] = 1.0;
  EXPECT_EQ(error_of(bad), "data.augment.shear: unknown key");
  bad = j;
  bad["data"]["ego_motion"] = "poses";
  EXPECT_EQ(error_of(bad).rfind("data.icp_voxel: needs data.ego_motion \"icp\"", 0), 0u) << error_of(bad);
  bad = j;
  bad["data"]["train"][0]["last_sweep"] = 4;  // first 3 + stride 2 = 5 at least
  EXPECT_EQ(error_of(bad).rfind("data.train[0].last_sweep: must be -1 or >= first_sweep + stride (5)", 0), 0u)
      << error_of(bad);
  bad = j;
  bad["data"]["patch_unexplained_share"] = 0.5;  // the sampling is still "window"
  EXPECT_EQ(error_of(bad).rfind("data.patch_unexplained_share: needs data.sampling \"patch\"", 0), 0u) << error_of(bad);
  bad["data"]["sampling"] = "patch";
  bad["data"]["patch_unexplained_min_m"] = 0.0;
  EXPECT_EQ(error_of(bad).rfind("data.patch_unexplained_min_m:", 0), 0u) << error_of(bad);
  bad = j;
  bad["data"]["train"][0]["kind"] = "pairs";
  EXPECT_EQ(error_of(bad).rfind("data.train[0].first_sweep: a sweep range applies to kind sequences only", 0), 0u)
      << error_of(bad);
}

TEST(TrainConfig, LearningRateDecaysStepwiseDownToTheFloor) {
  OptimConfig o;
  o.lr = 1.0;
  o.lr_decay = 0.5;
  o.lr_decay_every = 10;
  o.lr_min = 0.2;
  EXPECT_DOUBLE_EQ(o.learning_rate(1), 1.0);
  EXPECT_DOUBLE_EQ(o.learning_rate(10), 1.0);
  EXPECT_DOUBLE_EQ(o.learning_rate(11), 0.5);
  EXPECT_DOUBLE_EQ(o.learning_rate(21), 0.25);
  EXPECT_DOUBLE_EQ(o.learning_rate(31), 0.2);
}

TEST(TrainConfig, WarmUpRampsTheLearningRateLinearly) {
  OptimConfig o;
  o.lr = 2.0;
  o.warmup_steps = 4;
  EXPECT_DOUBLE_EQ(o.learning_rate(1), 0.5);
  EXPECT_DOUBLE_EQ(o.learning_rate(2), 1.0);
  EXPECT_DOUBLE_EQ(o.learning_rate(3), 1.5);
  EXPECT_DOUBLE_EQ(o.learning_rate(4), 2.0);
  EXPECT_DOUBLE_EQ(o.learning_rate(400), 2.0);
  // The warm-up scales the decayed rate, floor included.
  o.lr_decay = 0.5;
  o.lr_decay_every = 2;
  o.lr_min = 0.8;
  EXPECT_DOUBLE_EQ(o.learning_rate(3), 1.0 * 0.75);  // lr · 0.5, above the floor
  EXPECT_DOUBLE_EQ(o.learning_rate(1), 0.5);         // the ramp scales the floored rate
  EXPECT_DOUBLE_EQ(o.learning_rate(5), 0.8);
}

TEST(TrainConfig, ErrorsNameTheKey) {
  json j = minimal();
  j["optim"] = {{"lr", -1.0}};
  EXPECT_EQ(error_of(j).rfind("optim.lr: must be a finite number > 0", 0), 0u) << error_of(j);
  j = minimal();
  j["schedule"] = {{"batch_sise", 4}};
  EXPECT_EQ(error_of(j), "schedule.batch_sise: unknown key");
  j = minimal();
  j["objective"] = {{"lambda", 2.0}};
  EXPECT_EQ(error_of(j).rfind("objective.lambda: must lie in [0,1]", 0), 0u) << error_of(j);
  j = minimal();
  j["objective"] = {{"flip_prob", -0.1}};
  EXPECT_EQ(error_of(j).rfind("objective.flip_prob:", 0), 0u) << error_of(j);
  j = minimal();
  j["objective"] = {{"type", "supervised"}, {"w_gate", -1.0}};
  EXPECT_EQ(error_of(j).rfind("objective.w_gate: must be a finite number >= 0", 0), 0u) << error_of(j);
  j["objective"] = {{"type", "supervised"}, {"w_gate", 1.0}, {"gate_threshold", 0.0}};
  EXPECT_EQ(error_of(j).rfind("objective.gate_threshold: must be a finite number > 0", 0), 0u) << error_of(j);
  j["objective"] = {{"type", "supervised"}, {"gate_shapes_features", 1}};
  EXPECT_EQ(error_of(j).rfind("objective.gate_shapes_features:", 0), 0u) << error_of(j);
  j = minimal();
  j["optim"] = {{"warmup_steps", -1}};
  EXPECT_EQ(error_of(j).rfind("optim.warmup_steps:", 0), 0u) << error_of(j);
  j = minimal();
  j["optim"] = {{"gate_lr_scale", 0.0}};
  EXPECT_EQ(error_of(j).rfind("optim.gate_lr_scale: must be a finite number > 0", 0), 0u) << error_of(j);
  j = minimal();
  j["objective"] = {{"type", "unsupervised"}};
  EXPECT_EQ(error_of(j).rfind("objective.type: unknown value 'unsupervised'", 0), 0u) << error_of(j);
  j = minimal();
  j["data"]["num_points"] = "many";
  EXPECT_EQ(error_of(j).rfind("data.num_points: expected an integer", 0), 0u) << error_of(j);
  j = minimal();
  j["data"]["crop_fov_deg"] = 400.0;
  EXPECT_EQ(error_of(j).rfind("data.crop_fov_deg: must lie in (0, 360]", 0), 0u) << error_of(j);
  j = minimal();
  j["data"]["patch_moving_share"] = 1.5;
  EXPECT_EQ(error_of(j).rfind("data.patch_moving_share: must lie in [0, 1]", 0), 0u) << error_of(j);
  j = minimal();
  j["data"]["patch_moving_share"] = 0.5;
  j["data"]["sampling"] = "random";
  EXPECT_EQ(error_of(j).rfind("data.patch_moving_share: needs data.sampling \"patch\"", 0), 0u) << error_of(j);
  j = minimal();
  j["data"]["label_warp_share"] = -0.1;
  EXPECT_EQ(error_of(j).rfind("data.label_warp_share: must lie in [0,1]", 0), 0u) << error_of(j);
  j = minimal();
  j["data"]["features"] = "rgb";
  EXPECT_EQ(error_of(j).rfind("data.features: unknown features 'rgb'", 0), 0u) << error_of(j);
  j = minimal();
  j["schedule"] = {{"val_gate_threshold", 1.0}};
  EXPECT_EQ(error_of(j).rfind("schedule.val_gate_threshold: must lie in [0, 1), got 1", 0), 0u) << error_of(j);
  j = minimal();
  j["data"]["ground"] = "grass";
  EXPECT_EQ(error_of(j).rfind("data.ground:", 0), 0u) << error_of(j);
  j = minimal();
  j["model"] = {{"sa1", {{"npoint", 4096}}}};
  EXPECT_EQ(error_of(j).rfind("data.num_points: must be >= model.sa1.npoint (4096)", 0), 0u) << error_of(j);
  EXPECT_EQ(error_of(json{{"data", json::object()}}).rfind("data.train: required", 0), 0u);
  EXPECT_EQ(error_of(json::object()).rfind("data: required", 0), 0u);
  j = minimal();
  j["data"]["train"] = json::array({{{"path", "/a"}, {"stride", 0}}});
  EXPECT_EQ(error_of(j).rfind("data.train[0].stride: must be >= 1", 0), 0u) << error_of(j);
}

TEST(TrainConfig, RefusesATestSplitForValidation) {
  json j = minimal();
  j["data"]["val"] = "/data/kitti-like/test/";
  EXPECT_EQ(error_of(j).rfind("data.val[0].path: '/data/kitti-like/test/' is a test split", 0), 0u) << error_of(j);
  j["data"]["val"] = "/data/kitti-like/val";
  EXPECT_EQ(error_of(j), "<no error>");
}

}  // namespace
}  // namespace sceneflow::train

namespace sceneflow::train {
namespace {

TEST(TrainConfig, ReadsSimulatedSourcesEgoMotionLossFormAndZeroHead) {
  json j = {{"data",
             {{"train", json::array({{{"kind", "simulate"},
                                      {"preset", "kitti-like"},
                                      {"seed", 5},
                                      {"scenes", 1000},
                                      {"sim", {{"dt", 0.1}}}}})},
              {"ego_motion", "poses"},
              {"sampling", "patch"}}},
            {"init", {{"zero_head", true}}},
            {"objective", {{"type", "supervised"}, {"supervised_loss", "epe"}}}};
  const TrainConfig c = train_config_from_json(j);
  ASSERT_EQ(c.data.train.size(), 1u);
  EXPECT_EQ(c.data.train[0].kind, SourceKind::kSimulate);
  EXPECT_EQ(c.data.train[0].preset, "kitti-like");
  EXPECT_EQ(c.data.train[0].sim_seed, 5u);
  EXPECT_EQ(c.data.train[0].scenes, 1000);
  EXPECT_EQ(c.data.ego_motion, registration::EgoMotion::kPoses);
  EXPECT_EQ(c.data.sampling, PointSampling::kPatch);
  EXPECT_TRUE(c.init.zero_head);
  EXPECT_EQ(c.objective.supervised_loss, SupervisedLoss::kEpe);
  const json once = train_config_to_json(c);
  EXPECT_EQ(train_config_to_json(train_config_from_json(once)), once);
}

TEST(TrainConfig, BadSimulatedSourcesAndEgoMotionNameTheKey) {
  const auto key_of = [](json j) {
    try {
      train_config_from_json(j);
    } catch (const core::ConfigError& e) {
      return e.key();
    }
    return std::string("<no error>");
  };
  EXPECT_EQ(key_of({{"data", {{"train", json::array({{{"kind", "simulate"}}})}}}}), "data.train[0].preset");
  EXPECT_EQ(key_of({{"data", {{"train", json::array({{{"kind", "simulate"}, {"preset", "kitti-like"}, {"scenes", 0}}})}}}}),
            "data.train[0].scenes");
  EXPECT_EQ(key_of({{"data", {{"train", "/x"}, {"ego_motion", "gps"}}}}), "data.ego_motion");
  EXPECT_EQ(key_of({{"data", {{"train", "/x"}}}, {"objective", {{"supervised_loss", "l1"}}}}),
            "objective.supervised_loss");
  EXPECT_EQ(key_of({{"data", {{"train", "/x"}}}, {"init", {{"zero", true}}}}), "init.zero");
  EXPECT_EQ(key_of({{"data", {{"train", "/x"}}}, {"objective", {{"berhu_threshold", 0}}}}),
            "objective.berhu_threshold");
  EXPECT_EQ(key_of({{"data",
                     {{"train", "/x"},
                      {"val", json::array({{{"kind", "simulate"}, {"preset", "kitti-like"}, {"split", "test"}}})}}}}),
            "data.val[0].split");
}

}  // namespace
}  // namespace sceneflow::train
