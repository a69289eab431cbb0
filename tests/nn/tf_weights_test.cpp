#include "sceneflow/nn/tf_weights.hpp"

#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include <filesystem>

#include "sceneflow/core/error.hpp"
#include "small_model.hpp"
#include "support/synthetic_clouds.hpp"

namespace sceneflow {
namespace {

at::Tensor run(nn::FlowNet3D& model) {
  at::NoGradGuard no_grad;
  model->eval();
  const at::Tensor pos1 = test::uniform_cloud(1, 80, 1, at::kFloat, 4.0, 4.0, 1.0);
  const at::Tensor pos2 = test::uniform_cloud(1, 70, 2, at::kFloat, 4.0, 4.0, 1.0);
  return model->forward(pos1, pos2);
}

std::string import_error(nn::FlowNet3D& model, const io::NpzArchive& arrays) {
  try {
    nn::import_tf_weights(model, arrays, "ckpt.npz");
  } catch (const core::FileError& e) {
    EXPECT_EQ(e.path(), "ckpt.npz");
    return e.reason();
  }
  return "no error";
}

TEST(TfWeights, DefaultModelUsesTheOriginalVariableNamesAndShapes) {
  nn::FlowNet3D model;
  const io::NpzArchive arrays = nn::export_tf_weights(model);
  // Input widths worked out by hand from model_concat_upsa.py (xyz + features concatenations).
  const std::map<std::string, std::vector<std::int64_t>> expected{
      {"sa1/layer1/conv0/weights", {1, 1, 6, 32}},
      {"sa1/layer1/conv2/bn/moving_variance", {64}},
      {"sa1/layer2/conv0/weights", {1, 1, 67, 64}},
      {"diff/conv_diff_0/weights", {1, 1, 259, 128}},
      {"diff/conv_diff_2/bn/gamma", {128}},
      {"layer3/conv0/weights", {1, 1, 131, 128}},
      {"layer4/conv0/weights", {1, 1, 259, 256}},
      {"layer4/conv2/biases", {512}},
      {"up_sa_layer1/post-conv0/weights", {1, 1, 771, 256}},
      {"up_sa_layer1/post-conv1/weights", {1, 1, 256, 256}},
      {"up_sa_layer2/conv0/weights", {1, 1, 259, 128}},
      {"up_sa_layer2/post-conv0/weights", {1, 1, 512, 256}},
      {"up_sa_layer3/conv2/weights", {1, 1, 128, 256}},
      {"up_sa_layer3/post-conv0/weights", {1, 1, 320, 256}},
      {"fa_layer4/conv_0/weights", {1, 1, 259, 256}},
      {"fa_layer4/conv_1/bn/beta", {256}},
      {"fc1/weights", {1, 256, 128}},
      {"fc1/bn/moving_mean", {128}},
      {"fc2/weights", {1, 128, 3}},
      {"fc2/biases", {3}},
  };
  for (const auto& [name, shape] : expected) {
    ASSERT_TRUE(arrays.count(name)) << name;
    EXPECT_EQ(arrays.at(name).shape, shape) << name;
  }
  EXPECT_FALSE(arrays.count("up_sa_layer1/conv0/weights"));  // no MLP before pooling there
  EXPECT_FALSE(arrays.count("fc2/bn/gamma"));
  // 4 conv2d variables + 4 BN per layer, 6 for fc1, 2 for fc2.
  const std::size_t layers = 3 + 3 + 3 + 3 + 3 + 2 + (3 + 1) + (3 + 1) + 2;
  EXPECT_EQ(arrays.size(), layers * 6 + 6 + 2);
}

TEST(TfWeights, KernelsAreStoredAsCinByCout) {
  nn::FlowNet3D model(test::small_options());
  const io::NpzArchive arrays = nn::export_tf_weights(model);
  const auto& k = arrays.at("diff/conv_diff_1/weights");
  ASSERT_EQ(k.shape, (std::vector<std::int64_t>{1, 1, 32, 32}));
  const std::vector<float> v = k.to_float32();
  const at::Tensor w = model->flow_embedding->mlp->weight(1);  // [Cout, Cin]
  EXPECT_FLOAT_EQ(v[3 * 32 + 7], w[7][3].item<float>());      // kernel[0,0,cin=3,cout=7]
  const auto& fc = arrays.at("fc2/weights");
  EXPECT_FLOAT_EQ(fc.to_float32()[5 * 3 + 2], model->fc2->weight(0)[2][5].item<float>());
}

TEST(TfWeights, ExportImportRoundTripGivesIdenticalOutputs) {
  nn::FlowNet3D source(test::small_options().init_seed(1));
  test::randomize_batch_norm(source, 31);
  nn::FlowNet3D target(test::small_options().init_seed(2));
  ASSERT_FALSE(at::equal(run(source), run(target)));
  nn::import_tf_weights(target, nn::export_tf_weights(source), "memory");
  EXPECT_TRUE(at::equal(run(source), run(target)));
}

TEST(TfWeights, NpzFileRoundTripGivesIdenticalOutputs) {
  const std::string path =
      (std::filesystem::temp_directory_path() / ("sceneflow_tf_" + std::to_string(::getpid()) + ".npz")).string();
  nn::FlowNet3D source(test::small_options().init_seed(5));
  test::randomize_batch_norm(source, 41);
  nn::write_tf_weights(source, path);
  nn::FlowNet3D target(test::small_options().init_seed(6));
  nn::read_tf_weights(target, path);
  std::filesystem::remove(path);
  EXPECT_TRUE(at::equal(run(source), run(target)));
}

TEST(TfWeights, Float64ArraysAndExtraVariablesAreAccepted) {
  nn::FlowNet3D source(test::small_options().init_seed(1));
  io::NpzArchive arrays = nn::export_tf_weights(source);
  const auto values = arrays.at("fc2/biases").to_float32();
  arrays["fc2/biases"] = io::NpyArray::from_vector<double>({values.begin(), values.end()}, {3});
  arrays["fc2/biases/Adam"] = io::NpyArray::from_vector<float>({0, 0, 0}, {3});
  arrays["batch"] = io::NpyArray::from_vector<std::int64_t>({7}, {});
  nn::FlowNet3D target(test::small_options().init_seed(2));
  EXPECT_EQ(import_error(target, arrays), "no error");
  EXPECT_TRUE(at::equal(run(source), run(target)));
}

TEST(TfWeights, BadArchivesNameTheVariableAndLeaveTheModelUnchanged) {
  nn::FlowNet3D source(test::small_options().init_seed(1));
  nn::FlowNet3D target(test::small_options().init_seed(2));
  const at::Tensor before = run(target);
  io::NpzArchive missing = nn::export_tf_weights(source);
  missing.erase("layer3/conv1/bn/gamma");
  EXPECT_EQ(import_error(target, missing), "missing variable 'layer3/conv1/bn/gamma'");
  io::NpzArchive shaped = nn::export_tf_weights(source);
  shaped["sa1/layer1/conv0/weights"] = io::NpyArray::from_vector<float>(std::vector<float>(6 * 8), {6, 8});
  EXPECT_EQ(import_error(target, shaped),
            "variable 'sa1/layer1/conv0/weights' has shape [6,8], the model needs [1,1,6,8]");
  io::NpzArchive typed = nn::export_tf_weights(source);
  typed["fc2/biases"] = io::NpyArray::from_vector<std::int32_t>({1, 2, 3}, {3});
  EXPECT_EQ(import_error(target, typed), "variable 'fc2/biases' has dtype int32, expected float32 or float64");
  io::NpzArchive nan = nn::export_tf_weights(source);
  nan["fc2/biases"] = io::NpyArray::from_vector<float>({0.f, std::nanf(""), 0.f}, {3});
  EXPECT_EQ(import_error(target, nan), "variable 'fc2/biases' holds NaN or infinite values");
  EXPECT_TRUE(at::equal(before, run(target)));
}

}  // namespace
}  // namespace sceneflow
