#include "sceneflow/report/learning_curves.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "sceneflow/core/error.hpp"

namespace sceneflow::report {
namespace {

namespace fs = std::filesystem;

struct RunDir {
  RunDir() : path(fs::temp_directory_path() / ("sceneflow_curves_" + std::to_string(::getpid()))) {
    fs::create_directories(path);
    std::ofstream(path / "log.jsonl")
        << "{\"type\":\"start\",\"step\":0}\n"
        << "{\"type\":\"train\",\"step\":10,\"averaged_steps\":10,\"s_per_step\":0.5,\"loss\":1}\n"
        << "{\"type\":\"val\",\"step\":10,\"epe\":0.3,\"zero_epe\":0.4,\"loss\":2}\n"
        << "{\"type\":\"train\",\"step\":20,\"averaged_steps\":10,\"s_per_step\":1.5,\"loss\":1}\n"
        << "{\"type\":\"val\",\"step\":20,\"epe\":0.2,\"zero_epe\":0.4,\"loss\":1}\n"
        << "{\"type\":\"tra";  // a line cut by a kill
  }
  ~RunDir() { fs::remove_all(path); }
  fs::path path;
};

TEST(LearningCurves, ReadsValidationValuesWithStepsComputeTimeAndTheZeroLevel) {
  const RunDir run;
  const std::vector<CurvePoint> c = read_learning_curve(run.path.string(), "epe");
  ASSERT_EQ(c.size(), 2u);
  EXPECT_EQ(c[0].step, 10);
  EXPECT_DOUBLE_EQ(c[0].seconds, 5.0);
  EXPECT_DOUBLE_EQ(c[1].seconds, 20.0);  // 10 steps of 0.5 s, then 10 of 1.5 s
  EXPECT_DOUBLE_EQ(c[1].value, 0.2);
  EXPECT_DOUBLE_EQ(c[1].zero, 0.4);
  const std::vector<CurvePoint> loss = read_learning_curve(run.path.string(), "loss");
  EXPECT_LT(loss[0].zero, 0);  // no zero_loss in the log
  EXPECT_THROW(read_learning_curve(run.path.string(), "acc_strict"), core::FileError);
  EXPECT_THROW(read_learning_curve((run.path / "missing").string(), "epe"), core::FileError);
}

TEST(LearningCurves, WritesAPngAgainstStepsOrTime) {
  const RunDir run;
  const std::string png = (run.path / "curves.png").string();
  write_learning_curves({run.path.string()}, {"recipe"}, "epe", "time", png);
  std::ifstream in(png, std::ios::binary);
  char magic[4] = {};
  in.read(magic, 4);
  EXPECT_EQ(std::string(magic + 1, 3), "PNG");
  EXPECT_THROW(write_learning_curves({run.path.string()}, {}, "epe", "epoch", png), core::ConfigError);
}

}  // namespace
}  // namespace sceneflow::report
