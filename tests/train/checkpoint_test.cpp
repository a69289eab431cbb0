#include "sceneflow/train/checkpoint.hpp"

#include <ATen/ATen.h>
#include <gtest/gtest.h>
#include <torch/optim/adam.h>
#include <unistd.h>

#include <fstream>

#include "sceneflow/core/error.hpp"
#include "train_fixtures.hpp"

namespace sceneflow::train {
namespace {

namespace fs = std::filesystem;

// One Adam step on a fixed input so that weights, batch-norm statistics and optimiser moments are non-trivial.
void train_once(nn::FlowNet3D& model, torch::optim::Adam& adam, std::uint32_t seed) {
  at::manual_seed(seed);
  const at::Tensor a = at::rand({2, 64, 3}) * 4, b = at::rand({2, 64, 3}) * 4;
  model->train();
  adam.zero_grad();
  model->forward(a, b).pow(2).mean().backward();
  adam.step();
}

TrainState sample_state(std::int64_t step) {
  TrainState s;
  s.step = step;
  s.best_step = step - 1;
  s.best_value = 0.125;
  s.interval_sums = {{"loss", 1.5}, {"nn", 0.75}};
  s.interval_counts = {{"loss", 2}, {"nn", 1}};
  s.interval_steps = 2;
  return s;
}

TEST(Checkpoint, RestoresWeightsOptimiserStateAndConfigExactly) {
  const test::TempDir dir("ckpt");
  nn::FlowNet3D model(test::small_options().init_seed(2));
  torch::optim::Adam adam(model->parameters(), torch::optim::AdamOptions(1e-3));
  train_once(model, adam, 1);
  const nlohmann::json config = {{"seed", 3}, {"note", "kept verbatim"}};
  save_checkpoint(dir.str("c.pt"), model, adam, sample_state(7), config);

  nn::FlowNet3D restored(test::small_options().init_seed(99));
  torch::optim::Adam adam2(restored->parameters(), torch::optim::AdamOptions(1e-3));
  const CheckpointInfo info = load_checkpoint(dir.str("c.pt"), restored, adam2);
  EXPECT_EQ(info.config, config);
  EXPECT_EQ(info.state.step, 7);
  EXPECT_EQ(info.state.best_step, 6);
  EXPECT_EQ(info.state.interval_sums.at("nn"), 0.75);
  EXPECT_EQ(info.state.interval_counts.at("nn"), 1);
  const auto p1 = model->parameters(), p2 = restored->parameters();
  for (std::size_t i = 0; i < p1.size(); ++i) ASSERT_TRUE(at::equal(p1[i], p2[i])) << i;
  const auto b1 = model->buffers(), b2 = restored->buffers();
  for (std::size_t i = 0; i < b1.size(); ++i) ASSERT_TRUE(at::equal(b1[i], b2[i])) << i;
  // The next step is identical from the original and from the restored state (Adam moments restored).
  train_once(model, adam, 5);
  train_once(restored, adam2, 5);
  for (std::size_t i = 0; i < p1.size(); ++i) EXPECT_TRUE(at::equal(p1[i], p2[i])) << i;
}

TEST(Checkpoint, AFailedWriteLeavesThePreviousCheckpointIntactAndLoadable) {
  const test::TempDir dir("ckpt_fail");
  nn::FlowNet3D model(test::small_options());
  torch::optim::Adam adam(model->parameters(), torch::optim::AdamOptions(1e-3));
  train_once(model, adam, 1);
  const std::string path = dir.str("checkpoint.pt");
  save_checkpoint(path, model, adam, sample_state(4), {{"v", 1}});
  std::ifstream in(path, std::ios::binary);
  const std::string before((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());

  // A directory where the temporary file must go makes the write fail mid-way.
  fs::create_directories(path + ".tmp." + std::to_string(::getpid()));
  train_once(model, adam, 2);
  EXPECT_THROW(save_checkpoint(path, model, adam, sample_state(5), {{"v", 2}}), core::FileError);

  std::ifstream again(path, std::ios::binary);
  const std::string after((std::istreambuf_iterator<char>(again)), std::istreambuf_iterator<char>());
  EXPECT_EQ(before, after);
  nn::FlowNet3D restored(test::small_options());
  torch::optim::Adam adam2(restored->parameters(), torch::optim::AdamOptions(1e-3));
  const CheckpointInfo info = load_checkpoint(path, restored, adam2);
  EXPECT_EQ(info.state.step, 4);
  EXPECT_EQ(info.config["v"], 1);
}

TEST(Checkpoint, CorruptForeignAndMismatchedFilesAreReportedWithThePath) {
  const test::TempDir dir("ckpt_bad");
  const auto message = [](const std::function<void()>& f) {
    try {
      f();
    } catch (const core::FileError& e) {
      return std::string(e.what());
    }
    return std::string("<no error>");
  };
  std::ofstream(dir.str("junk.pt")) << "not a checkpoint";
  EXPECT_EQ(message([&] {
              read_checkpoint_info(dir.str("junk.pt"));
            }).rfind(dir.str("junk.pt") + ": not a readable checkpoint", 0),
            0u);
  EXPECT_EQ(message([&] { read_checkpoint_info(dir.str("none.pt")); }).rfind(dir.str("none.pt") + ":", 0), 0u);

  nn::FlowNet3D model(test::small_options());
  torch::optim::Adam adam(model->parameters(), torch::optim::AdamOptions(1e-3));
  save_checkpoint(dir.str("c.pt"), model, adam, sample_state(2), {});
  // Truncated: half of the bytes.
  std::ifstream in(dir.str("c.pt"), std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::ofstream(dir.str("half.pt"), std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  EXPECT_EQ(message([&] { read_checkpoint_info(dir.str("half.pt")); }).rfind(dir.str("half.pt") + ":", 0), 0u);

  nn::FlowNet3D other(test::small_options().fc(8));
  torch::optim::Adam adam2(other->parameters(), torch::optim::AdamOptions(1e-3));
  const std::string m = message([&] { load_checkpoint(dir.str("c.pt"), other, adam2); });
  EXPECT_NE(m.find("a checkpoint of a model built with other options"), std::string::npos) << m;
}

}  // namespace
}  // namespace sceneflow::train
