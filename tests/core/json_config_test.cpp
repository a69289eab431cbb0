#include "sceneflow/core/json_config.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>

#include "sceneflow/core/error.hpp"

namespace sceneflow::core {
namespace {

std::string write_temp(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + "/" + name;
  std::ofstream(path) << text;
  return path;
}

TEST(LoadJsonFile, ParsesObject) {
  const auto config = load_json_file(write_temp("ok.json", R"({"train": {"lr": 0.001}})"));
  EXPECT_DOUBLE_EQ(config["train"]["lr"].get<double>(), 0.001);
}

TEST(LoadJsonFile, MissingFileNamesPath) {
  try {
    load_json_file("/nonexistent/dir/config.json");
    FAIL();
  } catch (const FileError& e) {
    EXPECT_STREQ(e.what(), "/nonexistent/dir/config.json: cannot open file");
  }
}

TEST(LoadJsonFile, SyntaxErrorNamesPathAndByte) {
  const std::string path = write_temp("bad.json", "{\"a\": 1,, }");
  try {
    load_json_file(path);
    FAIL();
  } catch (const FileError& e) {
    EXPECT_EQ(e.path(), path);
    EXPECT_NE(e.reason().find("invalid JSON at byte"), std::string::npos);
  }
}

TEST(LoadJsonFile, NumberBeyondDoubleRangeNamesPath) {
  // The JSON library reports "1e999" as out_of_range, not as a parse error: still the file's one-line error.
  const std::string path = write_temp("huge.json", R"({"train": {"lr": -5e997}})");
  try {
    load_json_file(path);
    FAIL();
  } catch (const FileError& e) {
    EXPECT_EQ(e.path(), path);
    EXPECT_NE(e.reason().find("invalid JSON"), std::string::npos) << e.reason();
  }
}

TEST(LoadJsonFile, RejectsNonObject) { EXPECT_THROW(load_json_file(write_temp("array.json", "[1, 2]")), FileError); }

TEST(ApplyOverride, ParsesJsonValuesAndCreatesObjects) {
  nlohmann::json config = {{"train", {{"lr", 1e-4}}}};
  apply_overrides(config, {"train.lr=3e-4", "train.flip=false", "data.name=kitti", "model.mlp=[32,64]"});
  EXPECT_DOUBLE_EQ(config["train"]["lr"].get<double>(), 3e-4);
  EXPECT_FALSE(config["train"]["flip"].get<bool>());
  EXPECT_EQ(config["data"]["name"].get<std::string>(), "kitti");
  EXPECT_EQ(config["model"]["mlp"], nlohmann::json::array({32, 64}));
}

TEST(ApplyOverride, IndexesIntoArrays) {
  nlohmann::json config = {{"data", {{"train", {{{"path", "a"}}, {{"path", "b"}}}}}}};
  apply_override(config, "data.train.1.path=/data/kitti");
  EXPECT_EQ(config["data"]["train"][1]["path"], "/data/kitti");
  EXPECT_EQ(config["data"]["train"][0]["path"], "a");
  EXPECT_THROW(apply_override(config, "data.train.2.path=x"), ConfigError);
  EXPECT_THROW(apply_override(config, "data.train.first.path=x"), ConfigError);
  // An index beyond any integer type is the same one-line error, not std::out_of_range.
  EXPECT_THROW(apply_override(config, "data.train.123456789012345678901234567890.path=x"), ConfigError);
  // A value that is not UTF-8 would make every later dump of the config throw: refused here.
  EXPECT_THROW(apply_override(config, "data.train.0.path=\xff\xfe"), ConfigError);
  EXPECT_EQ(config["data"]["train"][0]["path"], "a");
}

TEST(ApplyOverride, RejectsMalformedAssignments) {
  nlohmann::json config = nlohmann::json::object();
  EXPECT_THROW(apply_override(config, "train.lr"), ConfigError);
  EXPECT_THROW(apply_override(config, "=3"), ConfigError);
  EXPECT_THROW(apply_override(config, "train..lr=3"), ConfigError);
  config["steps"] = 5;
  EXPECT_THROW(apply_override(config, "steps.max=3"), ConfigError);
}

TEST(RejectUnknownKeys, NamesTheTypo) {
  const nlohmann::json config = {{"lr", 1}, {"batchsize", 8}};
  try {
    reject_unknown_keys(config, {"lr", "batch_size"}, "train");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(), "train.batchsize: unknown key");
  }
}

}  // namespace
}  // namespace sceneflow::core
