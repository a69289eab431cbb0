#include "sceneflow/nn/flownet3d_options.hpp"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "sceneflow/core/error.hpp"
#include "sceneflow/nn/flownet3d.hpp"

namespace sceneflow {
namespace {

using nlohmann::json;

std::string config_error(const json& j) {
  try {
    nn::flownet3d_options_from_json(j);
  } catch (const core::ConfigError& e) {
    return e.what();
  }
  return "no error";
}

TEST(FlowNet3DOptions, DefaultsFollowTheOriginalModelConcatUpsa) {
  const nn::FlowNet3DOptions o;
  EXPECT_EQ(o.sa1().npoint(), 1024);
  EXPECT_DOUBLE_EQ(o.sa1().radius(), 0.5);
  EXPECT_EQ(o.sa1().nsample(), 16);
  EXPECT_EQ(o.sa1().mlp(), (std::vector<std::int64_t>{32, 32, 64}));
  EXPECT_FALSE(o.sa1().knn());
  EXPECT_EQ(o.sa2().npoint(), 256);
  EXPECT_EQ(o.sa2().mlp(), (std::vector<std::int64_t>{64, 64, 128}));
  EXPECT_EQ(o.flow_embedding().nsample(), 64);
  EXPECT_TRUE(o.flow_embedding().knn());
  EXPECT_EQ(o.flow_embedding().mlp(), (std::vector<std::int64_t>{128, 128, 128}));
  EXPECT_EQ(o.sa3().npoint(), 64);
  EXPECT_DOUBLE_EQ(o.sa3().radius(), 2.0);
  EXPECT_EQ(o.sa3().nsample(), 8);
  EXPECT_EQ(o.sa4().npoint(), 16);
  EXPECT_EQ(o.sa4().mlp(), (std::vector<std::int64_t>{256, 256, 512}));
  EXPECT_TRUE(o.up1().mlp().empty());
  EXPECT_EQ(o.up1().mlp2(), (std::vector<std::int64_t>{256, 256}));
  EXPECT_EQ(o.up2().mlp(), (std::vector<std::int64_t>{128, 128, 256}));
  EXPECT_EQ(o.up3().mlp2(), (std::vector<std::int64_t>{256}));
  EXPECT_EQ(o.up3().nsample(), 8);
  EXPECT_TRUE(o.up3().knn());
  EXPECT_EQ(o.fp(), (std::vector<std::int64_t>{256, 256}));
  EXPECT_EQ(o.fc(), 128);
  EXPECT_DOUBLE_EQ(o.bn_eps(), 1e-3);
  EXPECT_DOUBLE_EQ(o.bn_momentum(), 0.1);
  EXPECT_NO_THROW(o.validate());
}

TEST(FlowNet3DOptions, JsonRoundTripKeepsEveryValue) {
  nn::FlowNet3DOptions o;
  o.in_features(0).sa2(nn::SetConvOptions(200, 1.5, 12, {10, 20}).knn(true)).fc(64).bn_momentum(0.3);
  o.up2().radius(0.9).nsample(5).knn(false);
  o.init_seed(42);
  const json j = o;
  const nn::FlowNet3DOptions back = j.get<nn::FlowNet3DOptions>();
  EXPECT_EQ(json(back), j);
  EXPECT_EQ(back.sa2().npoint(), 200);
  EXPECT_TRUE(back.sa2().knn());
  EXPECT_EQ(back.up2().nsample(), 5);
  EXPECT_FALSE(back.up2().knn());
  EXPECT_EQ(back.init_seed(), 42u);
  EXPECT_FALSE(j.contains("motion_gate"));  // written only when set: ungated model files are unchanged
  o.motion_gate(true);
  const json gated = o;
  EXPECT_TRUE(gated.at("motion_gate").get<bool>());
  EXPECT_TRUE(gated.get<nn::FlowNet3DOptions>().motion_gate());
}

TEST(FlowNet3DOptions, MissingKeysKeepDefaults) {
  const auto o = nn::flownet3d_options_from_json(json{{"sa1", {{"npoint", 512}}}, {"fc", 32}});
  EXPECT_EQ(o.sa1().npoint(), 512);
  EXPECT_DOUBLE_EQ(o.sa1().radius(), 0.5);
  EXPECT_EQ(o.fc(), 32);
  EXPECT_EQ(o.sa2().npoint(), 256);
}

TEST(FlowNet3DOptions, UnknownKeyIsNamed) {
  EXPECT_EQ(config_error(json{{"sa1", {{"npoints", 5}}}}), "model.sa1.npoints: unknown key");
  EXPECT_EQ(config_error(json{{"dropout", 0.5}}), "model.dropout: unknown key");
}

TEST(FlowNet3DOptions, WrongTypeIsNamed) {
  EXPECT_EQ(config_error(json{{"sa1", {{"npoint", "many"}}}}), "model.sa1.npoint: expected an integer");
  EXPECT_EQ(config_error(json{{"up1", {{"mlp2", {1, "x"}}}}}), "model.up1.mlp2: expected an array of integers");
  EXPECT_EQ(config_error(json{{"flow_embedding", {{"knn", 1}}}}), "model.flow_embedding.knn: expected true or false");
  EXPECT_EQ(config_error(json{{"bn_eps", "small"}}), "model.bn_eps: expected a number");
}

TEST(FlowNet3DOptions, InvalidValuesAreNamed) {
  EXPECT_EQ(config_error(json{{"sa2", {{"npoint", 2000}}}}),
            "model.sa2.npoint: must not exceed model.sa1.npoint (1024), got 2000");
  EXPECT_EQ(config_error(json{{"sa3", {{"radius", 0.0}}}}).rfind("model.sa3.radius: must be a finite number > 0", 0),
            0u);
  EXPECT_EQ(config_error(json{{"sa1", {{"mlp", json::array()}}}}), "model.sa1.mlp: must list at least one layer width");
  EXPECT_EQ(config_error(json{{"fp", {256, 0}}}), "model.fp: layer 1 has width 0; widths must be >= 1");
  EXPECT_EQ(config_error(json{{"flow_embedding", {{"nsample", 0}}}}),
            "model.flow_embedding.nsample: must be >= 1, got 0");
  EXPECT_EQ(config_error(json{{"bn_momentum", 1.5}}).rfind("model.bn_momentum: must lie in [0, 1]", 0), 0u);
  EXPECT_EQ(config_error(json{{"in_features", -1}}), "model.in_features: must be >= 0, got -1");
  EXPECT_EQ(config_error(json{{"up2", {{"mlp2", json::array()}}}}),
            "model.up2.mlp2: must list at least one layer width");
}

TEST(FlowNet3DOptions, UpConvFirstMlpMayBeEmpty) {
  EXPECT_EQ(config_error(json{{"up2", {{"mlp", json::array()}}}}), "no error");
}

TEST(FlowNet3DOptions, ModelConstructorRejectsInvalidOptions) {
  nn::FlowNet3DOptions o;
  o.sa4().npoint(100);
  EXPECT_THROW(nn::FlowNet3D{o}, core::ConfigError);
}

TEST(FlowNet3DOptions, OriginalBatchNormMomentumSchedule) {
  EXPECT_DOUBLE_EQ(nn::original_bn_momentum(0), 0.5);
  EXPECT_DOUBLE_EQ(nn::original_bn_momentum(199999), 0.5);
  EXPECT_DOUBLE_EQ(nn::original_bn_momentum(200000), 0.25);
  EXPECT_DOUBLE_EQ(nn::original_bn_momentum(600000), 0.0625);
  EXPECT_DOUBLE_EQ(nn::original_bn_momentum(100000000), 0.01);  // TF decay clipped at 0.99
}

}  // namespace
}  // namespace sceneflow
