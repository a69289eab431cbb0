#include "sceneflow/nn/model_file.hpp"

#include <ATen/ATen.h>
#include <gtest/gtest.h>
#include <torch/csrc/jit/api/module.h>
#include <torch/serialize/archive.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "sceneflow/core/error.hpp"
#include "sceneflow/io/atomic_file.hpp"
#include "io/io_test_support.hpp"
#include "sceneflow/io/npz.hpp"
#include "sceneflow/io/zip_reader.hpp"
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

// Every member of an archive, to be written again by the test's own zip encoder (io_test_support).
std::vector<io::testing::ZipMember> members_of(const std::vector<std::uint8_t>& bytes) {
  const io::ZipReader reader(bytes.data(), bytes.size(), "archive");
  std::vector<io::testing::ZipMember> members;
  for (std::size_t i = 0; i < reader.entries().size(); ++i) {
    members.push_back({reader.entries()[i].name, reader.read(i, 64u << 20), !reader.entries()[i].stored, false});
  }
  return members;
}

TEST_F(ModelFile, AnArchiveRewrittenByAnotherZipWriterStillLoads) {
  // The positive control for the archive checks below: a stored archive of the same members passes them.
  nn::FlowNet3D model(test::small_options().init_seed(4));
  model->eval();
  nn::save_model(model, path("m.pt"));
  io::testing::write_bytes(path("repacked.pt"), io::testing::zip_bytes(members_of(io::read_file_bytes(path("m.pt")))));
  nn::FlowNet3D loaded = nn::load_model(path("repacked.pt"));
  EXPECT_TRUE(at::equal(run(model), run(loaded)));
}

TEST_F(ModelFile, CompressedMembersAreRefusedSoNoMemberInflatesBeyondTheFile) {
  nn::FlowNet3D model(test::small_options());
  nn::save_model(model, path("m.pt"));
  auto members = members_of(io::read_file_bytes(path("m.pt")));
  // A zip bomb's shape: a member of 64 MiB of zeros that deflates to a few dozen kB.
  members.push_back({members.front().name.substr(0, members.front().name.find('/')) + "/data/9999",
                     std::vector<std::uint8_t>(64u << 20, 0), true, false});
  io::testing::write_bytes(path("bomb.pt"), io::testing::zip_bytes(members));
  EXPECT_LT(io::read_file_bytes(path("bomb.pt")).size(), 2u << 20);
  EXPECT_NE(load_error(path("bomb.pt")).find("is compressed or encrypted"), std::string::npos);
}

TEST_F(ModelFile, MembersThatLibTorchArchivesNeverHoldAreRefused) {
  nn::FlowNet3D model(test::small_options());
  nn::save_model(model, path("m.pt"));
  auto members = members_of(io::read_file_bytes(path("m.pt")));
  const std::string top = members.front().name.substr(0, members.front().name.find('/'));
  members.push_back({top + "/extra/payload.so", io::testing::to_bytes("\x7f" "ELF"), false, false});
  io::testing::write_bytes(path("extra.pt"), io::testing::zip_bytes(members));
  EXPECT_NE(load_error(path("extra.pt")).find("unexpected member '" + top + "/extra/payload.so'"), std::string::npos);
  members.pop_back();
  members.push_back({"elsewhere/data.pkl", io::testing::to_bytes("x"), false, false});
  io::testing::write_bytes(path("two-tops.pt"), io::testing::zip_bytes(members));
  EXPECT_NE(load_error(path("two-tops.pt")).find("unexpected member 'elsewhere/data.pkl'"), std::string::npos);
}

TEST_F(ModelFile, TorchScriptWithCodeIsRefusedBeforeLibTorchCompilesIt) {
  // A TorchScript module that carries the model file's own attributes: only its method gives it away.
  const auto scripted = [](bool with_method) {
    torch::jit::Module m("Foreign");
    m.register_attribute("format", c10::StringType::get(), std::string(nn::kModelFormat));
    m.register_attribute("version", c10::IntType::get(), std::int64_t{1});
    m.register_attribute("options", c10::StringType::get(), std::string("{}"));
    if (with_method) m.define("def forward(self, x):\n    return x * 2\n");
    return m;
  };
  scripted(true).save(path("foreign.pt"));
  EXPECT_NE(load_error(path("foreign.pt")).find("defines TorchScript code"), std::string::npos);
  scripted(false).save(path("declared.pt"));
  EXPECT_EQ(load_error(path("declared.pt")).find("defines TorchScript code"), std::string::npos);
}

TEST_F(ModelFile, ASizeTheFileCannotHoldIsRefused) {
  nn::FlowNet3D model(test::small_options());
  nn::save_model(model, path("m.pt"));
  std::vector<std::uint8_t> bytes = io::testing::zip_bytes(members_of(io::read_file_bytes(path("m.pt"))));
  // Claim 2 GiB for the first member in the central directory (sizes at offsets 20 and 24 of its record).
  std::size_t at = 0;
  while (at + 4 <= bytes.size() && !(bytes[at] == 'P' && bytes[at + 1] == 'K' && bytes[at + 2] == 1 && bytes[at + 3] == 2)) {
    ++at;
  }
  ASSERT_LT(at + 46, bytes.size());
  for (const std::size_t field : {std::size_t{20}, std::size_t{24}}) {
    for (std::size_t k = 0; k < 4; ++k) bytes[at + field + k] = k == 3 ? 0x80 : 0x00;
  }
  io::testing::write_bytes(path("claim.pt"), bytes);
  const std::string error = load_error(path("claim.pt"));
  EXPECT_NE(error, "no error");
  EXPECT_TRUE(error.find("not a readable model file") != std::string::npos ||
              error.find("claims 2147483648 bytes") != std::string::npos)
      << error;
}

}  // namespace
}  // namespace sceneflow
