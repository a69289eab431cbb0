#include "sceneflow/nn/model_file.hpp"

#include <ATen/ATen.h>
#include <gtest/gtest.h>
#include <torch/serialize/archive.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "sceneflow/core/error.hpp"
#include "sceneflow/io/atomic_file.hpp"
#include "sceneflow/io/npz.hpp"
#include "small_model.hpp"
#include "support/synthetic_clouds.hpp"

namespace sceneflow {
namespace {

class ModelFile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("sceneflow_model_file_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  static std::string load_error(const std::string& p) {
    try {
      nn::load_model(p);
    } catch (const core::FileError& e) {
      EXPECT_EQ(e.path(), p);
      return e.reason();
    }
    return "no error";
  }

  std::filesystem::path dir_;
};

at::Tensor run(nn::FlowNet3D& model) {
  at::NoGradGuard no_grad;
  const at::Tensor pos1 = test::uniform_cloud(2, 72, 1, at::kFloat, 4.0, 4.0, 1.0);
  const at::Tensor pos2 = test::uniform_cloud(2, 68, 2, at::kFloat, 4.0, 4.0, 1.0);
  return model->forward(pos1, pos2, test::uniform_features(2, 72, 3, 3, at::kFloat),
                        test::uniform_features(2, 68, 3, 4, at::kFloat));
}

TEST_F(ModelFile, SaveLoadRoundTripGivesIdenticalOutputs) {
  nn::FlowNet3D model(test::small_options().init_seed(9).bn_momentum(0.2));
  test::randomize_batch_norm(model, 21);
  model->eval();
  nn::save_model(model, path("m.pt"));
  nn::FlowNet3D loaded = nn::load_model(path("m.pt"));
  EXPECT_FALSE(loaded->is_training());
  EXPECT_EQ(nn::flownet3d_options_to_json(loaded->options()), nn::flownet3d_options_to_json(model->options()));
  EXPECT_TRUE(at::equal(run(model), run(loaded)));
  EXPECT_EQ(nn::read_model_options(path("m.pt")).sa1().npoint(), 64);
}

TEST_F(ModelFile, MissingFileIsAFileErrorWithThePath) {
  EXPECT_NE(load_error(path("absent.pt")).find("no such file"), std::string::npos);
}

TEST_F(ModelFile, TruncatedFileIsAFileError) {
  nn::FlowNet3D model(test::small_options());
  nn::save_model(model, path("m.pt"));
  auto bytes = io::read_file_bytes(path("m.pt"));
  for (const std::size_t keep : {bytes.size() / 2, std::size_t{100}, std::size_t{3}}) {
    io::write_file_atomically(path("cut.pt"), std::vector<std::uint8_t>(bytes.begin(), bytes.begin() + keep));
    EXPECT_NE(load_error(path("cut.pt")), "no error") << keep;
  }
}

TEST_F(ModelFile, GarbageAndEmptyFilesAreFileErrors) {
  io::write_file_atomically(path("junk.pt"), std::vector<std::uint8_t>(5000, 0x5a));
  EXPECT_NE(load_error(path("junk.pt")).find("not a readable model file"), std::string::npos);
  io::write_file_atomically(path("empty.pt"), {});
  EXPECT_NE(load_error(path("empty.pt")).find("empty file"), std::string::npos);
}

TEST_F(ModelFile, OtherKindsOfFileAreRejected) {
  // A zip archive of another kind (an .npz) and a torch archive without the format tag.
  io::write_npz(path("a.npz"), {{"x", io::NpyArray::from_vector<float>({1, 2}, {2})}});
  EXPECT_NE(load_error(path("a.npz")), "no error");
  torch::serialize::OutputArchive archive;
  archive.write("weights", at::ones({3}));
  archive.save_to(path("other.pt"));
  EXPECT_NE(load_error(path("other.pt")).find("format tag"), std::string::npos);
}

TEST_F(ModelFile, NewerVersionIsRejected) {
  torch::serialize::OutputArchive archive;
  archive.write("format", c10::IValue(std::string(nn::kModelFormat)));
  archive.write("version", c10::IValue(std::int64_t{99}));
  archive.write("options", c10::IValue(std::string("{}")));
  archive.save_to(path("new.pt"));
  EXPECT_NE(load_error(path("new.pt")).find("version 99 is not supported"), std::string::npos);
}

TEST_F(ModelFile, InvalidStoredOptionsAreNamed) {
  torch::serialize::OutputArchive archive;
  archive.write("format", c10::IValue(std::string(nn::kModelFormat)));
  archive.write("version", c10::IValue(std::int64_t{1}));
  archive.write("options", c10::IValue(std::string(R"({"sa1": {"npoint": -3}})")));
  archive.save_to(path("bad.pt"));
  EXPECT_NE(load_error(path("bad.pt")).find("invalid model options: options.sa1.npoint"), std::string::npos);
}

TEST_F(ModelFile, WeightsThatDoNotMatchTheOptionsAreRejected) {
  nn::FlowNet3D small(test::small_options());
  torch::serialize::OutputArchive archive;
  archive.write("format", c10::IValue(std::string(nn::kModelFormat)));
  archive.write("version", c10::IValue(std::int64_t{1}));
  auto other = test::small_options();
  other.fc(24);
  archive.write("options", c10::IValue(nn::flownet3d_options_to_json(other).dump()));
  torch::serialize::OutputArchive state;
  for (const auto& item : small->named_parameters()) state.write(item.key(), item.value());
  for (const auto& item : small->named_buffers()) state.write(item.key(), item.value(), true);
  archive.write("state", state);
  archive.save_to(path("mismatch.pt"));
  EXPECT_NE(load_error(path("mismatch.pt")).find("tensor 'fc1.conv0_weight' has shape [16, 32]"),
            std::string::npos);
}

}  // namespace
}  // namespace sceneflow
