// End-to-end checks of the sceneflow executable: exit codes, one-line errors,
// and the convert/info commands on files made here.

#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <thread>

#include "command_run.hpp"
#include "nn/small_model.hpp"
#include "sceneflow/io/arrays.hpp"
#include "sceneflow/io/atomic_file.hpp"
#include "sceneflow/io/cloud_file.hpp"
#include "sceneflow/io/npy.hpp"
#include "sceneflow/io/pair_file.hpp"
#include "sceneflow/io/poses.hpp"
#include "sceneflow/io/scene_flow_npz.hpp"
#include "sceneflow/nn/model_file.hpp"

namespace sceneflow {
namespace {

using CliRun = test::CommandRun;

CliRun run(const std::string& args) { return test::run_command(std::string(SCENEFLOW_CLI_PATH) + " " + args); }

std::string temp_dir(const std::string& name) {
  const std::string dir = ::testing::TempDir() + "/sceneflow_cli_" + name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

core::FramePair labeled_pair(std::int64_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(-5.f, 5.f);
  core::FramePair pair;
  pair.pos1.resize(n, 3);
  pair.pos2.resize(n, 3);
  pair.flow = core::Points(n, 3);
  for (std::int64_t i = 0; i < n; ++i) {
    pair.pos1.row(i) << u(rng), u(rng), (i % 4 == 0) ? -1.73f : u(rng) * 0.2f;
    pair.flow->row(i) << 0.5f, 0.f, 0.f;
    pair.pos2.row(i) = pair.pos1.row(i) + pair.flow->row(i);
  }
  pair.labels["ground"].resize(static_cast<std::size_t>(n));
  for (std::int64_t i = 0; i < n; ++i) pair.labels["ground"][static_cast<std::size_t>(i)] = i % 4 == 0;
  pair.labels2["ground"] = pair.labels["ground"];
  return pair;
}

TEST(Cli, VersionAndHelpExitZero) {
  const CliRun version = run("--version");
  EXPECT_EQ(version.code, 0);
  EXPECT_NE(version.output.find("sceneflow "), std::string::npos);
  for (const char* command : {"", "info ", "convert "}) {
    EXPECT_EQ(run(std::string(command) + "--help").code, 0) << command;
  }
}

TEST(Cli, UsageErrorsExitTwoWithOneLine) {
  const CliRun no_command = run("");
  EXPECT_EQ(no_command.code, 2);
  const CliRun unknown = run("frobnicate");
  EXPECT_EQ(unknown.code, 2);
  EXPECT_NE(unknown.output.find("usage error"), std::string::npos);
  const CliRun bad_threads = run("--threads -3 info x");
  EXPECT_EQ(bad_threads.code, 2);
  EXPECT_NE(bad_threads.output.find("--threads"), std::string::npos);
  // NaN and infinities pass a range check; every floating-point option refuses them by name.
  const std::string dir = temp_dir("non-finite");
  for (const std::string option :
       {"--cluster-radius nan", "--rigid-flow-distance inf", "--moving-threshold -inf", "--height-threshold nan"}) {
    const CliRun r = run("eval " + dir + " --baseline zero " + option);
    EXPECT_EQ(r.code, 2) << option << ": " << r.output;
    EXPECT_NE(r.output.find(option.substr(0, option.find(' ')) + ": Value"), std::string::npos) << r.output;
  }
  const CliRun infer = run("infer " + dir + " --max-range nan");
  EXPECT_EQ(infer.code, 2) << infer.output;
  EXPECT_NE(infer.output.find("--max-range"), std::string::npos) << infer.output;
}

TEST(Cli, MissingFileIsARuntimeErrorNamingThePath) {
  const std::string dir = temp_dir("missing");
  const CliRun r = run("info " + dir + "/nothing.npz");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.output.find(dir + "/nothing.npz"), std::string::npos);
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
}

TEST(Cli, CorruptFileIsARuntimeErrorNamingThePath) {
  const std::string dir = temp_dir("corrupt");
  const std::string path = dir + "/scene.npz";
  FILE* f = std::fopen(path.c_str(), "wb");
  std::fputs("PK\x03\x04 definitely not a zip", f);
  std::fclose(f);
  const CliRun r = run("convert " + path + " " + dir + "/out.ply");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.output.find(path), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(dir + "/out.ply"));
}

TEST(Cli, ConvertRemovesGroundAndSubsamplesAPair) {
  const std::string dir = temp_dir("convert_pair");
  io::write_kitti_sceneflow(dir + "/scene.npz", labeled_pair(400, 1));
  const CliRun r = run("convert " + dir + "/scene.npz " + dir + "/out.npz --ground labels --subsample 64 --seed 3");
  ASSERT_EQ(r.code, 0) << r.output;
  const core::FramePair out = io::read_kitti_sceneflow(dir + "/out.npz");
  ASSERT_EQ(out.pos1.rows(), 64);
  ASSERT_EQ(out.pos2.rows(), 64);
  ASSERT_TRUE(out.flow.has_value());
  for (Eigen::Index i = 0; i < out.pos1.rows(); ++i) {
    EXPECT_GT(out.pos1(i, 2), -1.5f);  // ground (z = -1.73) removed
    EXPECT_FLOAT_EQ((*out.flow)(i, 0), 0.5f);
  }
}

TEST(Cli, ConvertWritesFrameOneWithFlowFieldsToPly) {
  const std::string dir = temp_dir("convert_ply");
  io::write_kitti_sceneflow(dir + "/scene.npz", labeled_pair(50, 2));
  const CliRun r = run("convert " + dir + "/scene.npz " + dir + "/frame1.ply");
  ASSERT_EQ(r.code, 0) << r.output;
  const core::PointCloud cloud = io::read_cloud(dir + "/frame1.ply");
  EXPECT_EQ(cloud.size(), 50);
  ASSERT_EQ(cloud.fields.count("flow_x"), 1u);
  EXPECT_FLOAT_EQ(cloud.fields.at("flow_x")[7], 0.5f);
  const CliRun info = run("info " + dir + "/frame1.ply");
  EXPECT_EQ(info.code, 0);
  EXPECT_NE(info.output.find("50 points"), std::string::npos);
}

TEST(Cli, ConvertRejectsBadGroundMethod) {
  const std::string dir = temp_dir("bad_ground");
  io::write_kitti_sceneflow(dir + "/scene.npz", labeled_pair(10, 3));
  const CliRun r = run("convert " + dir + "/scene.npz " + dir + "/o.npz --ground plane");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("--ground"), std::string::npos);
}

TEST(Cli, ReproduceRejectsABadProfileBeforeAnyWork) {
  const std::string dir = temp_dir("bad_profile");
  const std::string profile = dir + "/p.json";
  {
    std::FILE* f = std::fopen(profile.c_str(), "w");
    ASSERT_NE(f, nullptr);
    std::fputs(R"({"steps": {"nuscenes": 10, "kitti": 10}, "protocol": "windows"})", f);
    std::fclose(f);
  }
  CliRun r = run("reproduce --profile " + profile + " --out " + dir + "/out");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.output.find("profile.protocol: must be chunks, interpolate or patches"), std::string::npos) << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir + "/out/data")) << "no dataset may be written for a bad profile";
  r = run("reproduce --profile " + profile + " --set protocol=interpolate --set nuscenes_crop_fov_deg=0 --out " + dir +
          "/out");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.output.find("profile.nuscenes_crop_fov_deg"), std::string::npos) << r.output;
  r = run("reproduce --profile " + profile + " --set protocol=interpolate --pretrained " + dir + "/missing.pt --out " +
          dir + "/out2");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.output.find("missing.pt"), std::string::npos) << r.output;
}

TEST(Cli, ReproduceContinuesAStageKilledAfterItsLastCheckpoint) {
  // A kill after a stage's checkpoint but before its model-last.pt and its entry in state.json: the rerun resumes
  // the stage from the checkpoint (without the stage's --init, which a resumed run refuses) and writes the model
  // the uninterrupted run wrote.
  const std::string dir = temp_dir("reproduce_resume");
  nn::FlowNet3D model(test::small_options());
  nn::save_model(model, dir + "/pre.pt");
  {
    std::ofstream(dir + "/p.json") << R"({"name": "tiny", "tables": ["table1"], "seeds": [1], "data_seed": 3,
      "data": {"kitti-like": {"train": 3, "test": 2}, "nuscenes-like": {"train": 2, "val": 1, "sweeps": 2, "test": 0},
               "flying": {"train": 4, "val": 2}},
      "num_points": 128, "batch_size": 2, "protocol": "interpolate", "nuscenes_crop_fov_deg": 90,
      "steps": {"nuscenes": 2, "kitti": 2}, "val_every": 0, "render_scenes": 0})";
  }
  const std::string command =
      "reproduce --profile " + dir + "/p.json --pretrained " + dir + "/pre.pt --out " + dir + "/out";
  CliRun r = run(command);
  ASSERT_EQ(r.code, 0) << r.output;
  const std::string stage = dir + "/out/runs/kitti-sup-s1";
  ASSERT_TRUE(std::filesystem::exists(stage + "/checkpoint.pt"));
  const std::vector<std::uint8_t> before = io::read_file_bytes(stage + "/model-last.pt");
  std::filesystem::remove(stage + "/model-last.pt");
  nlohmann::json state = nlohmann::json::parse(std::ifstream(dir + "/out/state.json"));
  ASSERT_EQ(state["stages"].erase("train/kitti-sup-s1"), 1u) << state.dump();
  std::ofstream(dir + "/out/state.json") << state.dump();
  r = run(command);
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_EQ(io::read_file_bytes(stage + "/model-last.pt"), before);
  // A rerun with a rendered test scene rewrites only the report: its render, and its viewer where three.js is.
  r = run(command + " --set render_scenes=1");
  ASSERT_EQ(r.code, 0) << r.output;
  std::ifstream in(dir + "/out/report.md");
  const std::string report((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(report.find("render_scene0.png"), std::string::npos);
  if (r.output.find("no 3D viewer in the report") == std::string::npos) {
    EXPECT_NE(report.find("[viewer.html](viewer.html)"), std::string::npos) << report;
    EXPECT_TRUE(std::filesystem::exists(dir + "/out/viewer.html"));
  }
}

// `reproduce --profile quick` from a folder outside the repository: the profile, its pre-training config and the
// shipped pre-trained model are found among the shipped files (here the source tree the binary was built from), not
// by paths relative to the working directory. The sizes are cut to seconds; the files are the shipped ones.
TEST(Cli, ReproduceQuickRunsFromOutsideTheRepository) {
  const std::string dir = temp_dir("reproduce_elsewhere");
  ASSERT_FALSE(std::filesystem::exists(dir + "/configs"));
  const std::string sizes =
      " --set data.kitti-like.train=3 --set data.kitti-like.test=2 --set data.nuscenes-like.train=2"
      " --set data.nuscenes-like.val=1 --set data.nuscenes-like.sweeps=2 --set data.flying.train=4"
      " --set data.flying.val=2 --set num_points=512 --set batch_size=2 --set steps.nuscenes=2 --set steps.kitti=2"
      " --set seeds=[1] --set render_scenes=0";
  const CliRun r = test::run_command("cd " + dir + " && " + std::string(SCENEFLOW_CLI_PATH) +
                                     " --quiet reproduce --profile quick --out here" + sizes);
  ASSERT_EQ(r.code, 0) << r.output;
  ASSERT_TRUE(std::filesystem::exists(dir + "/here/report.md")) << r.output;
  const nlohmann::json report = nlohmann::json::parse(std::ifstream(dir + "/here/report.json"));
  const std::string pretrained = report.at("provenance").at("pretrained").get<std::string>();
  EXPECT_TRUE(std::filesystem::path(pretrained).is_absolute()) << pretrained;
  EXPECT_EQ(std::filesystem::path(pretrained).filename(), "flownet3d-flying-small.pt");
  EXPECT_TRUE(std::filesystem::exists(pretrained)) << pretrained;
  // A profile that is not shipped and not a file is still an error naming it.
  const CliRun missing =
      test::run_command("cd " + dir + " && " + std::string(SCENEFLOW_CLI_PATH) + " reproduce --profile nosuchprofile --out x");
  EXPECT_EQ(missing.code, 1) << missing.output;
  EXPECT_NE(missing.output.find("configs/reproduce/nosuchprofile.json"), std::string::npos) << missing.output;
}

TEST(Cli, InferWritesFlowForEveryPointAndPrintsMetrics) {
  const std::string dir = temp_dir("infer");
  nn::FlowNet3D model(test::small_options());
  nn::save_model(model, dir + "/model.pt");
  io::write_kitti_sceneflow(dir + "/scene.npz", labeled_pair(300, 4));
  const CliRun r = run("infer -m " + dir + "/model.pt " + dir +
                       "/scene.npz --num-points 128 --protocol chunks-all -o " + dir + "/flow.npy");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("EPE3D"), std::string::npos);
  const io::NpyArray flow = io::read_npy(dir + "/flow.npy");
  EXPECT_EQ(flow.shape, (std::vector<std::int64_t>{300, 3}));

  const CliRun ply = run("infer -m " + dir + "/model.pt " + dir + "/scene.npz --num-points 128 -o " + dir + "/f.ply");
  ASSERT_EQ(ply.code, 0) << ply.output;
  const core::PointCloud cloud = io::read_cloud(dir + "/f.ply");
  EXPECT_EQ(cloud.size(), 300);
  EXPECT_EQ(cloud.fields.count("red"), 1u);
  EXPECT_EQ(cloud.fields.count("flow_z"), 1u);

  // A mistyped output name fails before the network runs.
  const CliRun bad = run("infer -m " + dir + "/model.pt " + dir + "/scene.npz --num-points 128 -o " + dir + "/f.txt");
  EXPECT_EQ(bad.code, 1) << bad.output;
  EXPECT_NE(bad.output.find("f.txt: output must end in .npy"), std::string::npos) << bad.output;
  EXPECT_EQ(bad.output.find("points at t"), std::string::npos) << bad.output;
}

TEST(Cli, EvalScoresModelsUnderEachEgoMotionBesideTheReferenceBaselines) {
  const std::string dir = temp_dir("eval_ego");
  nn::FlowNet3D model(test::small_options());
  nn::save_model(model, dir + "/model.pt");
  std::filesystem::create_directories(dir + "/data/test");
  std::filesystem::create_directories(dir + "/data/train");
  core::FramePair pair = labeled_pair(300, 7);
  pair.ego_motion = Eigen::Matrix4d::Identity();
  (*pair.ego_motion)(0, 3) = 0.5;  // the flow of labeled_pair: a 0.5 m translation in x
  io::write_kitti_sceneflow(dir + "/data/test/000000.npz", pair);
  io::write_kitti_sceneflow(dir + "/data/train/000000.npz", labeled_pair(200, 8));
  const CliRun r = run("eval " + dir + "/data/test -m " + dir +
                       "/model.pt --num-points 128 --protocol patches "
                       "--ego-motion none --ego-motion poses --ego-motion icp --baseline mean-flow "
                       "--baseline oracle-translation --baseline oracle-rigid --by-object-motion --json " +
                       dir + "/eval.json");
  ASSERT_EQ(r.code, 0) << r.output;
  for (const char* name : {"[ego poses]", "[ego icp]", "mean flow of data/train", "oracle translation (labels)",
                           "oracle rigid (labels)", "moving points by their object's own motion"}) {
    EXPECT_NE(r.output.find(name), std::string::npos) << name << "\n" << r.output;
  }

  const CliRun no_train = run("eval " + dir + "/data/train --baseline mean-flow");
  EXPECT_EQ(no_train.code, 2) << no_train.output;
  EXPECT_NE(no_train.output.find("--mean-flow-from"), std::string::npos) << no_train.output;
  const CliRun bad = run("eval " + dir + "/data/test -m " + dir + "/model.pt --ego-motion gps");
  EXPECT_EQ(bad.code, 2) << bad.output;
  EXPECT_NE(bad.output.find("--ego-motion"), std::string::npos) << bad.output;
  // A pair without poses under `poses` is one line naming the problem, not a crash.
  io::write_kitti_sceneflow(dir + "/data/test/000000.npz", labeled_pair(300, 7));
  const CliRun no_poses = run("infer -m " + dir + "/model.pt " + dir +
                              "/data/test/000000.npz --num-points 128 "
                              "--ego-motion poses");
  EXPECT_EQ(no_poses.code, 1) << no_poses.output;
  EXPECT_NE(no_poses.output.find("poses"), std::string::npos) << no_poses.output;
  // A hard gate needs a model with a motion gate.
  for (const std::string& command : {"eval " + dir + "/data/test", "infer " + dir + "/data/test/000000.npz"}) {
    const CliRun ungated = run(command + " -m " + dir + "/model.pt --num-points 128 --gate-threshold 0.5");
    EXPECT_EQ(ungated.code, 2) << ungated.output;
    EXPECT_NE(ungated.output.find("--gate-threshold: " + dir + "/model.pt has no motion gate"), std::string::npos)
        << ungated.output;
    const CliRun no_pass = run(command + " -m " + dir + "/model.pt --num-points 128 --passes 0");
    EXPECT_EQ(no_pass.code, 2) << no_pass.output;
    EXPECT_NE(no_pass.output.find("--passes"), std::string::npos) << no_pass.output;
    const CliRun bad_features = run(command + " -m " + dir + "/model.pt --num-points 128 --features rgb");
    EXPECT_EQ(bad_features.code, 2) << bad_features.output;
    EXPECT_NE(bad_features.output.find("--features"), std::string::npos) << bad_features.output;
    // Colour features on pairs that have none: one line naming what is missing.
    const CliRun no_colours = run(command + " -m " + dir + "/model.pt --num-points 128 --features color");
    EXPECT_EQ(no_colours.code, 1) << no_colours.output;
    EXPECT_NE(no_colours.output.find("no color1"), std::string::npos) << no_colours.output;
  }
  // Two passes of a model run and score.
  const CliRun two = run("eval " + dir + "/data/test -m " + dir + "/model.pt --num-points 128 --passes 2");
  EXPECT_EQ(two.code, 0) << two.output;
  EXPECT_NE(two.output.find("EPE3D"), std::string::npos) << two.output;
}

TEST(Cli, EvalContinuesFromItsJournalWithTheScoresOfAnUninterruptedRun) {
  const std::string dir = temp_dir("eval_journal");
  std::filesystem::create_directories(dir + "/data");
  for (int i = 0; i < 3; ++i) {
    core::FramePair pair = labeled_pair(1500, 20 + i);
    pair.labels["class"].assign(1500, i == 1 ? 1 : 7);  // a building in the middle pair, cars around it
    io::write_kitti_sceneflow(dir + "/data/00000" + std::to_string(i) + ".npz", pair);
  }
  const std::string args = "eval " + dir + "/data --baseline zero --baseline icp --refine none --refine clusters ";
  const CliRun whole = run(args + "--journal " + dir + "/whole.jsonl --json " + dir + "/whole.json");
  ASSERT_EQ(whole.code, 0) << whole.output;
  // Killed while writing the second pair's record: the header, the first record and half a line.
  std::ifstream in(dir + "/whole.jsonl");
  std::string header, first, second;
  std::getline(in, header);
  std::getline(in, first);
  std::getline(in, second);
  {
    std::ofstream cut(dir + "/cut.jsonl", std::ios::binary);
    // The first record's times are marked, to see that the resumed run took the record instead of redoing it.
    nlohmann::json kept = nlohmann::json::parse(first);
    for (auto& score : kept["scores"]) score["seconds"] = 999.0;
    cut << header << "\n" << kept.dump() << "\n" << second.substr(0, second.size() / 2);
  }
  const CliRun resumed = run(args + "--journal " + dir + "/cut.jsonl --json " + dir + "/resumed.json");
  ASSERT_EQ(resumed.code, 0) << resumed.output;
  const auto methods = [](const std::string& path) {
    std::ifstream file(path);
    nlohmann::json j = nlohmann::json::parse(file)["methods"];
    for (auto& m : j) m.erase("seconds_per_pair");
    return j;
  };
  const nlohmann::json expected = methods(dir + "/whole.json");
  ASSERT_EQ(expected.size(), 4u);
  EXPECT_EQ(methods(dir + "/resumed.json"), expected);
  std::ifstream resumed_file(dir + "/resumed.json");
  EXPECT_GT(nlohmann::json::parse(resumed_file)["methods"][0]["seconds_per_pair"].get<double>(), 999.0 / 3);
  std::ifstream again(dir + "/cut.jsonl");
  std::string line, second_again;
  int lines = 0;
  while (std::getline(again, line)) {
    if (++lines == 3) second_again = line;
  }
  EXPECT_EQ(lines, 4);
  EXPECT_EQ(nlohmann::json::parse(second_again)["file"], dir + "/data/000001.npz");  // scored again, in order

  // The same journal under other methods is refused with its name, and left as it was.
  const std::string before = [&] {
    std::ifstream f(dir + "/cut.jsonl", std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
  }();
  const CliRun other = run("eval " + dir + "/data --baseline zero --journal " + dir + "/cut.jsonl");
  EXPECT_EQ(other.code, 1) << other.output;
  EXPECT_NE(other.output.find("cut.jsonl"), std::string::npos) << other.output;
  std::ifstream f(dir + "/cut.jsonl", std::ios::binary);
  EXPECT_EQ(std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()), before);
}

TEST(Cli, EvalAndInferRefineByRigidClusters) {
  const std::string dir = temp_dir("eval_refine");
  std::filesystem::create_directories(dir + "/data");
  // Every point moves by the same 0.5 m: the clusters' ICP finds it from zero flow. All of it is a "car"
  // (class 7) that moves with the sensor, so the three-way split puts every point in foreground-static.
  core::FramePair pair = labeled_pair(3000, 9);
  pair.labels["class"].assign(3000, 7);
  io::write_kitti_sceneflow(dir + "/data/000000.npz", pair);
  const CliRun r =
      run("eval " + dir + "/data --baseline zero --refine none --refine clusters --json " + dir + "/eval.json");
  ASSERT_EQ(r.code, 0) << r.output;
  std::ifstream in(dir + "/eval.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  ASSERT_EQ(j["methods"].size(), 2u);
  EXPECT_EQ(j["methods"][1]["name"], "zero flow [refine clusters]");
  const double plain = j["methods"][0]["all"]["per_point"]["epe"].get<double>();
  const double refined = j["methods"][1]["all"]["per_point"]["epe"].get<double>();
  EXPECT_NEAR(plain, 0.5, 1e-4);
  EXPECT_LT(refined, 0.05) << r.output;
  EXPECT_NE(r.output.find("three-way EPE"), std::string::npos) << r.output;
  const nlohmann::json& three_way = j["methods"][0]["three_way"]["full"];
  EXPECT_EQ(three_way["foreground_static"]["points"].get<int>(),
            j["methods"][0]["all"]["per_point"]["points"].get<int>());
  EXPECT_TRUE(three_way["foreground_dynamic"]["epe"].is_null());
  EXPECT_NEAR(three_way["epe_3way"].get<double>(), 0.5, 1e-4);
  EXPECT_GT(j["methods"][1]["seconds_per_pair"].get<double>(), 0.0);

  const CliRun bad = run("eval " + dir + "/data --baseline zero --refine magic");
  EXPECT_EQ(bad.code, 2) << bad.output;
  EXPECT_NE(bad.output.find("--refine"), std::string::npos) << bad.output;
  // Either ICP metric, for the ego motion and for the clusters; the run records which.
  const CliRun plane = run("eval " + dir +
                           "/data --baseline zero --refine clusters --cluster-icp-metric "
                           "point-to-plane --icp-metric point-to-point --json " +
                           dir + "/plane.json");
  ASSERT_EQ(plane.code, 0) << plane.output;
  std::ifstream plane_in(dir + "/plane.json");
  const nlohmann::json p = nlohmann::json::parse(plane_in);
  EXPECT_EQ(p["icp_metric"], "point-to-point");
  EXPECT_LT(p["methods"][0]["all"]["per_point"]["epe"].get<double>(), 0.05) << plane.output;
  // --cluster-min-motion listens to a network's own flow only: a baseline is refined as without it.
  const CliRun guided = run("eval " + dir + "/data --baseline zero --refine clusters --cluster-min-motion 0.1 --json " +
                            dir + "/guided.json");
  ASSERT_EQ(guided.code, 0) << guided.output;
  std::ifstream guided_in(dir + "/guided.json");
  const nlohmann::json g = nlohmann::json::parse(guided_in);
  EXPECT_DOUBLE_EQ(g["methods"][0]["all"]["per_point"]["epe"].get<double>(), refined);
  for (const char* bad : {"--cluster-min-motion -1", "--cluster-max-extent -1", "--cluster-min-constraint 1.5"}) {
    const CliRun bad_value = run("eval " + dir + "/data --baseline zero --refine clusters " + bad);
    EXPECT_EQ(bad_value.code, 2) << bad_value.output;
    const std::string flag = std::string(bad).substr(0, std::string(bad).find(' '));
    EXPECT_NE(bad_value.output.find(flag), std::string::npos) << bad_value.output;
  }
  for (const char* flag : {"--icp-metric", "--cluster-icp-metric"}) {
    const CliRun bad_metric = run("eval " + dir + "/data --baseline icp " + flag + " point-to-line");
    EXPECT_EQ(bad_metric.code, 2) << bad_metric.output;
    EXPECT_NE(bad_metric.output.find(flag), std::string::npos) << bad_metric.output;
  }
  nn::FlowNet3D model(test::small_options());
  nn::save_model(model, dir + "/model.pt");
  const CliRun infer =
      run("infer -m " + dir + "/model.pt " + dir + "/data/000000.npz --num-points 128 --refine clusters");
  EXPECT_EQ(infer.code, 0) << infer.output;
  EXPECT_NE(infer.output.find("metrics: EPE3D"), std::string::npos) << infer.output;

  // tto fine-tunes the network, so it needs one; with a model it is scored beside the plain prediction.
  const CliRun no_model = run("eval " + dir + "/data --baseline zero --refine tto");
  EXPECT_EQ(no_model.code, 2) << no_model.output;
  EXPECT_NE(no_model.output.find("--model"), std::string::npos) << no_model.output;
  const CliRun tto = run("eval " + dir + "/data -m " + dir +
                         "/model.pt --num-points 128 --baseline zero --refine none "
                         "--refine tto+clusters --tto-steps 2 --json " +
                         dir + "/tto.json");
  ASSERT_EQ(tto.code, 0) << tto.output;
  std::ifstream tto_in(dir + "/tto.json");
  const nlohmann::json t = nlohmann::json::parse(tto_in);
  ASSERT_EQ(t["methods"].size(), 3u);  // the model, the model refined, zero flow (tto refines networks only)
  EXPECT_EQ(t["methods"][1]["name"], dir + "/model.pt [refine tto+clusters]");
  // The rigid step refines baselines too: zero flow agrees with the identity, so it stays zero flow.
  const CliRun rigid =
      run("eval " + dir + "/data --baseline zero --refine rigid --refine rigid+clusters --json " + dir + "/rigid.json");
  ASSERT_EQ(rigid.code, 0) << rigid.output;
  const nlohmann::json rigid_json = nlohmann::json::parse(std::ifstream(dir + "/rigid.json"))["methods"];
  ASSERT_EQ(rigid_json.size(), 2u);
  EXPECT_EQ(rigid_json[0]["name"], "zero flow [refine rigid]");
  EXPECT_NEAR(rigid_json[0]["all"]["per_point"]["epe"].get<double>(), 0.5, 1e-4);  // zero flow's, as above
  const CliRun bad_rigid = run("eval " + dir + "/data --baseline zero --refine rigid --rigid-surface-distance 0");
  EXPECT_EQ(bad_rigid.code, 2) << bad_rigid.output;
  EXPECT_NE(bad_rigid.output.find("--rigid-surface-distance"), std::string::npos) << bad_rigid.output;
  const CliRun nsfp = run("eval " + dir + "/data --baseline nsfp --nsfp-iterations 3");
  EXPECT_EQ(nsfp.code, 0) << nsfp.output;
  EXPECT_NE(nsfp.output.find("NSFP"), std::string::npos) << nsfp.output;
  const CliRun bad_steps = run("infer -m " + dir + "/model.pt " + dir + "/data/000000.npz --refine tto --tto-lr -1");
  EXPECT_EQ(bad_steps.code, 2) << bad_steps.output;
  EXPECT_NE(bad_steps.output.find("--tto-lr"), std::string::npos) << bad_steps.output;
}

TEST(Cli, CurvesPlotsRunsAndNamesAMissingLog) {
  const std::string dir = temp_dir("curves");
  std::FILE* f = std::fopen((dir + "/log.jsonl").c_str(), "wb");
  ASSERT_NE(f, nullptr);
  std::fputs("{\"type\":\"val\",\"step\":5,\"epe\":0.5}\n", f);
  std::fclose(f);
  const CliRun ok = run("curves " + dir + " -o " + dir + "/c.png --x time");
  ASSERT_EQ(ok.code, 0) << ok.output;
  EXPECT_TRUE(std::filesystem::exists(dir + "/c.png"));
  std::filesystem::create_directories(dir + "/empty");
  const CliRun missing = run("curves " + dir + "/empty -o " + dir + "/d.png");
  EXPECT_EQ(missing.code, 1) << missing.output;
  EXPECT_NE(missing.output.find("log.jsonl"), std::string::npos) << missing.output;
}

TEST(Cli, InferRendersThePredictionAsPng) {
  const std::string dir = temp_dir("infer_render");
  nn::FlowNet3D model(test::small_options());
  nn::save_model(model, dir + "/model.pt");
  io::write_kitti_sceneflow(dir + "/scene.npz", labeled_pair(300, 6));
  const CliRun r = run("infer -m " + dir + "/model.pt " + dir +
                       "/scene.npz --num-points 128 --ground labels --render " + dir + "/pair.png");
  ASSERT_EQ(r.code, 0) << r.output;
  std::FILE* f = std::fopen((dir + "/pair.png").c_str(), "rb");
  ASSERT_NE(f, nullptr);
  std::array<unsigned char, 24> head{};
  ASSERT_EQ(std::fread(head.data(), 1, head.size(), f), head.size());
  std::fclose(f);
  EXPECT_EQ(head[1], 'P');
  EXPECT_EQ(head[2], 'N');
  EXPECT_EQ(head[3], 'G');
  const auto be32 = [&](int at) {
    return (std::uint32_t{head[at]} << 24) | (std::uint32_t{head[at + 1]} << 16) | (std::uint32_t{head[at + 2]} << 8) |
           std::uint32_t{head[at + 3]};
  };
  // Prediction and ground truth, two views each, plus the flow-coloured view: a 2-column grid of 3 rows.
  EXPECT_GT(be32(16), 0u);
  EXPECT_GT(be32(20), be32(16));

  const CliRun bad =
      run("infer -m " + dir + "/model.pt " + dir + "/scene.npz --num-points 128 --render " + dir + "/pair.jpg");
  EXPECT_EQ(bad.code, 2) << bad.output;
  EXPECT_NE(bad.output.find("--render"), std::string::npos) << bad.output;
  EXPECT_FALSE(std::filesystem::exists(dir + "/pair.jpg"));
}

TEST(Cli, InferRejectsACorruptModelFile) {
  const std::string dir = temp_dir("infer_bad_model");
  io::write_kitti_sceneflow(dir + "/scene.npz", labeled_pair(300, 5));
  FILE* f = std::fopen((dir + "/model.pt").c_str(), "wb");
  std::fputs("not a model", f);
  std::fclose(f);
  const CliRun r = run("infer -m " + dir + "/model.pt " + dir + "/scene.npz");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.output.find(dir + "/model.pt"), std::string::npos);
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
}

// A plain folder of sweeps with poses.txt, the vehicle 0.5 m further along x at each sweep, the world static: every
// point's flow between consecutive sweeps is (-0.5, 0, 0) in the sensor frame.
std::string write_sweeps_log(const std::string& dir) {
  std::filesystem::create_directories(dir);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<float> u(-20.f, 20.f);
  core::Points world(400, 3);
  for (Eigen::Index i = 0; i < world.rows(); ++i) world.row(i) << u(rng), u(rng), 0.1f * u(rng);
  std::vector<Eigen::Matrix4d> poses;
  for (int k = 0; k < 3; ++k) {
    core::PointCloud sweep;
    sweep.xyz = world;
    sweep.xyz.col(0).array() -= 0.5f * static_cast<float>(k);
    io::write_cloud(dir + "/s" + std::to_string(k) + ".ply", sweep);
    Eigen::Matrix4d pose = Eigen::Matrix4d::Identity();
    pose(0, 3) = 0.5 * k;
    poses.push_back(pose);
  }
  io::write_poses(dir + "/poses.txt", poses);
  return dir;
}

TEST(Cli, EvalFirstStartsALogAtThatPairAndRefusesOnePastTheEnd) {
  const std::string dir = temp_dir("eval_first");
  const std::string log = write_sweeps_log(dir + "/log");  // 3 sweeps: pairs s0 and s1
  const CliRun all = run("eval --format sweeps " + log + " --baseline zero --per-scene");
  ASSERT_EQ(all.code, 0) << all.output;
  EXPECT_NE(all.output.find("2 pairs"), std::string::npos) << all.output;
  const CliRun second = run("eval --format sweeps " + log + " --baseline zero --per-scene --first 1");
  ASSERT_EQ(second.code, 0) << second.output;
  EXPECT_NE(second.output.find("1 pairs"), std::string::npos) << second.output;
  EXPECT_NE(second.output.find("s1"), std::string::npos) << second.output;
  EXPECT_EQ(second.output.find("s0 "), std::string::npos) << second.output;
  const CliRun past = run("eval --format sweeps " + log + " --baseline zero --first 2");
  EXPECT_NE(past.code, 0);
  EXPECT_NE(past.output.find("--first: 2 is past the last pair of"), std::string::npos) << past.output;
}

TEST(Cli, InferRunsOverALogWithoutANetwork) {
  const std::string dir = temp_dir("infer_log");
  const std::string log = write_sweeps_log(dir + "/log");
  const CliRun r = run("infer --format sweeps " + log + " --ego-motion poses -o " + dir + "/flow");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("2 pairs"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("peak memory"), std::string::npos) << r.output;
  for (const char* name : {"s0", "s1"}) {
    const core::Points flow = io::points_from_array(io::read_npy(dir + "/flow/" + name + ".npy"), name, "flow");
    ASSERT_EQ(flow.rows(), 400);
    EXPECT_LT((flow.rowwise() - Eigen::RowVector3f(-0.5f, 0.f, 0.f)).cwiseAbs().maxCoeff(), 1e-4f) << name;
  }
  EXPECT_FALSE(std::filesystem::exists(dir + "/flow/s2.npy"));  // the last sweep starts no pair
}

TEST(Cli, InferStreamsTheLabelFreePipelineOverALogWithTheFlowsOfThePairByPairPath) {
  const std::string dir = temp_dir("infer_stream");
  const CliRun sim = run("simulate --preset nuscenes-like --seed 2 --train 0 --val 0 --test 1 --sweeps 4 --out " + dir +
                         "/data");
  ASSERT_EQ(sim.code, 0) << sim.output;
  const std::string log = dir + "/data/test/seq_0000/sweeps";
  const std::string common = "infer --format sweeps " + log +
                             " --ground ransac --ego-motion odometry --refine clusters --cluster-max-points 1000 -o ";
  // Streamed (no network, under the odometry) ...
  const CliRun streamed = run(common + dir + "/streamed");
  ASSERT_EQ(streamed.code, 0) << streamed.output;
  EXPECT_NE(streamed.output.find("3 pairs"), std::string::npos) << streamed.output;
  EXPECT_NE(streamed.output.find("its reading overlapped"), std::string::npos) << streamed.output;
  // ... and pair by pair (pseudo-labels need the pairs themselves): the same flows, to the byte.
  const CliRun paired = run(common + dir + "/paired --pseudo-labels " + dir + "/pseudo");
  ASSERT_EQ(paired.code, 0) << paired.output;
  EXPECT_NE(paired.output.find("reading included"), std::string::npos) << paired.output;
  for (const char* name : {"000000.pcd", "000001.pcd", "000002.pcd"}) {  // named after frame t's sweep
    const std::string a_path = dir + "/streamed/" + name + ".npy", b_path = dir + "/paired/" + name + ".npy";
    ASSERT_TRUE(std::filesystem::exists(a_path)) << a_path;
    EXPECT_EQ(io::read_file_bytes(a_path), io::read_file_bytes(b_path)) << name;
    EXPECT_TRUE(std::filesystem::exists(dir + "/streamed/" + name + ".ego.json")) << name;
  }
  EXPECT_FALSE(std::filesystem::exists(dir + "/streamed/000003.pcd.npy"));  // the last sweep starts no pair
}

double method_epe(const nlohmann::json& j, const std::string& name) {
  for (const auto& m : j["methods"]) {
    if (m["name"] == name) return m["all"]["per_point"]["epe"].get<double>();
  }
  ADD_FAILURE() << "no method " << name;
  return 0;
}

TEST(Cli, AHighwaySpeedEgoMotionIsSearchedForAndAPoorFitNeverSilent) {
  const std::string dir = temp_dir("highway");
  {
    std::ofstream config(dir + "/fast.json");
    config << R"({"world": {"ego_speed_mps": [24, 26]}})";
  }
  const CliRun sim =
      run("simulate --preset kitti-like --config " + dir + "/fast.json --seed 5 --train 0 --test 1 --out " + dir + "/data");
  ASSERT_EQ(sim.code, 0) << sim.output;
  const auto parse = [](const std::string& path) {
    std::ifstream in(path);
    return nlohmann::json::parse(in);
  };
  const std::string pair = dir + "/data/test/000000.npz";
  // Without the search, ICP from the identity slides metres along the street: a warning, and the record says so.
  const CliRun off = run("infer " + pair + " --ground labels --ego-motion icp --icp-search 0 -o " + dir + "/off.npy");
  ASSERT_EQ(off.code, 0) << off.output;
  EXPECT_NE(off.output.find("warning: 000000.npz: the ego motion fits poorly"), std::string::npos) << off.output;
  const nlohmann::json bad = parse(dir + "/off.ego.json");
  EXPECT_EQ(bad["fit"]["poor"], true);
  EXPECT_LT(bad["fit"]["inlier_share"].get<double>(), 0.65);
  // With it (the default), the motion is found: no warning, and the flow's error is centimetres.
  const CliRun on = run("infer " + pair + " --ground labels --ego-motion icp -o " + dir + "/on.npy");
  ASSERT_EQ(on.code, 0) << on.output;
  EXPECT_EQ(on.output.find("warning"), std::string::npos) << on.output;
  const nlohmann::json good = parse(dir + "/on.ego.json");
  EXPECT_EQ(good["fit"]["poor"], false);
  // The static world moves 2.4-2.6 m backwards in the sensor's frame; the slid estimate fell well short of it.
  const double found = good["ego_motion"][0][3].get<double>(), slid = bad["ego_motion"][0][3].get<double>();
  EXPECT_NEAR(found, -2.5, 0.15);
  EXPECT_GT(std::abs(found - slid), 0.5);
  const CliRun eval = run("eval " + dir + "/data/test --baseline icp --icp-search 0 --json " + dir + "/eval.json");
  ASSERT_EQ(eval.code, 0) << eval.output;
  EXPECT_NE(eval.output.find("ego-motion fit"), std::string::npos) << eval.output;
  const nlohmann::json e = parse(dir + "/eval.json")["methods"][0]["ego_motion"];
  EXPECT_EQ(e["wrong"], 1);
  EXPECT_EQ(e["wrong_flagged"], 1);
}

TEST(Cli, DeskewFlowRecoversRollingShutterSweepsFlowAndNeedsAnEgoMotion) {
  const std::string dir = temp_dir("deskew_flow");
  {
    std::ofstream config(dir + "/raw.json");
    config << R"({"sensor": {"rolling_shutter": true}, "world": {"ego_speed_mps": [12, 14]}})";
  }
  const CliRun sim = run("simulate --preset kitti-like --config " + dir + "/raw.json --seed 3 --train 0 --test 2 --out " +
                         dir + "/data");
  ASSERT_EQ(sim.code, 0) << sim.output;
  const std::string eval = "eval " + dir + "/data/test --baseline zero --baseline icp --icp-voxel 0.3 --json ";
  const CliRun plain = run(eval + dir + "/plain.json");
  ASSERT_EQ(plain.code, 0) << plain.output;
  const CliRun deskewed = run(eval + dir + "/deskewed.json --deskew-flow");
  ASSERT_EQ(deskewed.code, 0) << deskewed.output;
  const auto parse = [](const std::string& path) {
    std::ifstream in(path);
    return nlohmann::json::parse(in);
  };
  const nlohmann::json a = parse(dir + "/plain.json"), b = parse(dir + "/deskewed.json");
  EXPECT_EQ(b["deskew_flow"], true);
  // At 12-14 m/s the front quarter of a sweep is smeared by up to 0.2 m; ICP's flow between deskewed frames
  // removes most of it, while zero flow has no motion to deskew by and scores the same.
  EXPECT_LT(method_epe(b, "ICP rigid"), 0.75 * method_epe(a, "ICP rigid"));
  EXPECT_EQ(method_epe(b, "zero flow"), method_epe(a, "zero flow"));

  const CliRun infer = run("infer " + dir + "/data/test --ego-motion poses --deskew-flow -o " + dir + "/flow");
  ASSERT_EQ(infer.code, 0) << infer.output;
  EXPECT_TRUE(std::filesystem::exists(dir + "/flow/000000.npy")) << infer.output;
  const CliRun no_ego = run("infer " + dir + "/data/test --deskew-flow -o " + dir + "/flow2");
  EXPECT_NE(no_ego.code, 0);
  EXPECT_NE(no_ego.output.find("--deskew-flow"), std::string::npos) << no_ego.output;
  const CliRun bad_rate = run(eval + dir + "/x.json --deskew-flow --sweep-rate 0");
  EXPECT_EQ(bad_rate.code, 2) << bad_rate.output;
  EXPECT_NE(bad_rate.output.find("--sweep-rate"), std::string::npos) << bad_rate.output;
}

TEST(Cli, InfoStatsPrintsOneRowOfSweepStatisticsPerPath) {
  const std::string dir = temp_dir("info_stats");
  std::filesystem::create_directories(dir + "/pairs");
  io::write_kitti_sceneflow(dir + "/pairs/000000.npz", labeled_pair(3000, 9));
  io::write_kitti_sceneflow(dir + "/pairs/000001.npz", labeled_pair(3000, 10));
  const CliRun r = run("info --stats " + dir + "/pairs " + dir + "/pairs/000000.npz");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("nn<10"), std::string::npos) << r.output;
  // The folder holds two sweeps of 3,000 points, the file one.
  EXPECT_NE(r.output.find("/pairs                "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("     2     3000 |"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("     1     3000 |"), std::string::npos) << r.output;
  const CliRun bad = run("info --stats " + dir + "/pairs --every 0");
  EXPECT_EQ(bad.code, 2) << bad.output;
  EXPECT_NE(bad.output.find("--every"), std::string::npos) << bad.output;
}

TEST(Cli, InferWritesPairsLabeledByTheEstimateAndNeverOverItsInput) {
  const std::string dir = temp_dir("pseudo_labels");
  std::filesystem::create_directories(dir + "/in");
  core::FramePair pair = labeled_pair(300, 5);  // every point moves by (0.5, 0, 0)
  Eigen::Matrix4d pose = Eigen::Matrix4d::Identity();
  pose.topLeftCorner<3, 3>() = Eigen::AngleAxisd(0.02, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  pose(0, 3) = 0.3;  // the stored ego motion, not the truth
  pair.ego_motion = pose;
  pair.dt = 0.1;
  pair.labels["object_id"].assign(300, 7);
  pair.labels["valid"].assign(300, 1);
  io::write_kitti_sceneflow(dir + "/in/a.npz", pair);

  const CliRun r = run("infer " + dir + "/in --ground labels --ego-motion poses --pseudo-labels " + dir + "/out");
  ASSERT_EQ(r.code, 0) << r.output;
  const core::FramePair out = io::read_pair(dir + "/out/a.npz");
  ASSERT_EQ(out.pos1.rows(), 300);
  EXPECT_EQ((out.pos1 - pair.pos1).cwiseAbs().maxCoeff(), 0.f);
  EXPECT_EQ((out.pos2 - pair.pos2).cwiseAbs().maxCoeff(), 0.f);
  ASSERT_TRUE(out.flow && out.ego_motion && out.dt);
  EXPECT_LT((*out.ego_motion - pose).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_DOUBLE_EQ(*out.dt, 0.1);
  // The flow is the stored ego motion's, T·p − p, for every point (the ground gets the same rigid flow).
  for (Eigen::Index i = 0; i < 300; ++i) {
    const Eigen::Vector3d p = pair.pos1.row(i).transpose().cast<double>();
    const Eigen::Vector3d expected = pose.topLeftCorner<3, 3>() * p + pose.topRightCorner<3, 1>() - p;
    EXPECT_LT((out.flow->row(i).transpose().cast<double>() - expected).norm(), 1e-5) << i;
  }
  // Only the ground labels travel; the truth does not.
  EXPECT_EQ(out.labels.size(), 1u);
  EXPECT_EQ(out.labels.at("ground"), pair.labels.at("ground"));
  EXPECT_EQ(out.labels2.at("ground"), pair.labels2.at("ground"));

  // Refused over the input folder, which stays as it was.
  const CliRun over = run("infer " + dir + "/in --ground labels --ego-motion poses --pseudo-labels " + dir + "/in");
  EXPECT_EQ(over.code, 2) << over.output;
  EXPECT_NE(over.output.find("--pseudo-labels"), std::string::npos) << over.output;
  const core::FramePair kept = io::read_pair(dir + "/in/a.npz");
  EXPECT_EQ((*kept.flow - *pair.flow).cwiseAbs().maxCoeff(), 0.f);
  EXPECT_EQ(kept.labels.count("object_id"), 1u);
}

TEST(Cli, ConvertWritesALogAsPairFilesWithTheirEgoMotion) {
  const std::string dir = temp_dir("convert_log");
  const std::string log = write_sweeps_log(dir + "/log");
  const CliRun r = run("convert " + log + " " + dir + "/pairs --format sweeps");
  ASSERT_EQ(r.code, 0) << r.output;
  const core::FramePair pair = io::read_pair(dir + "/pairs/s1.npz");
  EXPECT_EQ(pair.pos1.rows(), 400);
  ASSERT_TRUE(pair.ego_motion.has_value());
  EXPECT_NEAR((*pair.ego_motion)(0, 3), -0.5, 1e-9);
  EXPECT_FALSE(std::filesystem::exists(dir + "/pairs/s2.npz"));
}

TEST(Cli, UnrecognisedFoldersAndMisplacedLogOptionsAreOneLineErrors) {
  const std::string dir = temp_dir("log_errors");
  std::filesystem::create_directories(dir + "/empty");
  CliRun r = run("infer " + dir + "/empty --ego-motion icp");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.output.find("not a driving log"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("av2 (sensors/lidar/*.feather)"), std::string::npos) << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
  r = run("convert " + dir + "/empty " + dir + "/out");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.output.find("not a driving log"), std::string::npos) << r.output;
  r = run("infer " + dir + "/empty");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("--model"), std::string::npos) << r.output;
  io::write_kitti_sceneflow(dir + "/scene.npz", labeled_pair(100, 3));
  r = run("infer " + dir + "/scene.npz --ego-motion icp --format kitti");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("--format"), std::string::npos) << r.output;
  r = run("infer " + dir + "/scene.npz --ego-motion icp --refine tto");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("needs --model"), std::string::npos) << r.output;
}

// `view` needs three.js (scripts/setup.sh's npm ci); without it the command's one-line error says so.
bool viewer_missing(const CliRun& r) { return r.code == 1 && r.output.find("three.js") != std::string::npos; }

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

TEST(Cli, ViewWritesOneSelfContainedPageForAPairAndItsFlow) {
  const std::string dir = temp_dir("view_pair");
  io::write_kitti_sceneflow(dir + "/scene.npz", labeled_pair(200, 5));
  io::write_npy(dir + "/flow.npy", io::array_from_points(core::Points::Constant(200, 3, 0.4f)));
  const CliRun r = run("view " + dir + "/scene.npz --flow " + dir + "/flow.npy -o " + dir + "/view.html --arrows 50");
  if (viewer_missing(r)) GTEST_SKIP() << r.output;
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("1 pairs, 400 points"), std::string::npos) << r.output;
  const std::string page = read_text(dir + "/view.html");
  EXPECT_NE(page.find("\"name\":\"prediction\""), std::string::npos);
  EXPECT_NE(page.find("\"groundTruth\":{"), std::string::npos);
  EXPECT_NE(page.find("\"arrowCount\":50"), std::string::npos);
  EXPECT_NE(page.find("data-specifier=\"three/addons/controls/OrbitControls.js\""), std::string::npos);
  EXPECT_EQ(page.find("src=\"http"), std::string::npos);  // nothing fetched
}

TEST(Cli, ViewOfAFolderPairsEachFileWithItsInferOutput) {
  const std::string dir = temp_dir("view_folder");
  std::filesystem::create_directories(dir + "/pairs");
  io::write_kitti_sceneflow(dir + "/pairs/a.npz", labeled_pair(100, 6));
  io::write_kitti_sceneflow(dir + "/pairs/b.npz", labeled_pair(120, 7));
  CliRun r = run("infer " + dir + "/pairs --ego-motion icp -o " + dir + "/flows");
  ASSERT_EQ(r.code, 0) << r.output;
  r = run("view " + dir + "/pairs --flow " + dir + "/flows -o " + dir + "/view.html --ground labels");
  if (viewer_missing(r)) GTEST_SKIP() << r.output;
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("2 pairs"), std::string::npos) << r.output;
  const std::string page = read_text(dir + "/view.html");
  EXPECT_NE(page.find("\"name\":\"a\""), std::string::npos);
  EXPECT_NE(page.find("\"name\":\"b\""), std::string::npos);
  EXPECT_NE(page.find("\"n1\":75"), std::string::npos);  // a quarter of the points is ground
  std::filesystem::remove(dir + "/flows/b.npy");
  r = run("view " + dir + "/pairs --flow " + dir + "/flows -o " + dir + "/view2.html");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.output.find(dir + "/flows/b.npy"), std::string::npos) << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir + "/view2.html"));
}

TEST(Cli, ViewRejectsAFlowOfTheWrongLengthOrWithNaNNamingTheFile) {
  const std::string dir = temp_dir("view_errors");
  io::write_kitti_sceneflow(dir + "/scene.npz", labeled_pair(50, 8));
  io::write_npy(dir + "/short.npy", io::array_from_points(core::Points::Zero(49, 3)));
  core::Points nan = core::Points::Zero(50, 3);
  nan(7, 1) = std::numeric_limits<float>::quiet_NaN();
  io::write_npy(dir + "/nan.npy", io::array_from_points(nan));
  CliRun r = run("view " + dir + "/scene.npz --flow " + dir + "/short.npy -o " + dir + "/v.html");
  if (viewer_missing(r)) GTEST_SKIP() << r.output;
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.output.find(dir + "/short.npy"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("49 flow rows"), std::string::npos) << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
  r = run("view " + dir + "/scene.npz --flow " + dir + "/nan.npy -o " + dir + "/v.html");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.output.find(dir + "/nan.npy: flow row 7 is not finite"), std::string::npos) << r.output;
  r = run("view " + dir + "/scene.npz -o " + dir + "/v.png");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("--out"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir + "/v.html"));
}

TEST(Cli, InferViewWritesTheViewerOfThePrediction) {
  const std::string dir = temp_dir("infer_view");
  io::write_kitti_sceneflow(dir + "/scene.npz", labeled_pair(80, 9));
  const CliRun r = run("infer " + dir + "/scene.npz --ego-motion icp --view " + dir + "/scene.html");
  if (viewer_missing(r)) GTEST_SKIP() << r.output;
  ASSERT_EQ(r.code, 0) << r.output;
  const std::string page = read_text(dir + "/scene.html");
  EXPECT_NE(page.find("\"name\":\"prediction\""), std::string::npos);
  EXPECT_NE(page.find("\"n1\":80"), std::string::npos);
  EXPECT_EQ(run("infer " + dir + "/scene.npz --ego-motion icp --view " + dir + "/scene.png").code, 2);
}

// `count` labeled 256-point pairs 000000.npz ... in `folder`, seeds first_seed, first_seed + 1, ...
void write_training_pairs(const std::string& folder, int count, std::uint64_t first_seed) {
  std::filesystem::create_directories(folder);
  for (int i = 0; i < count; ++i) {
    io::write_kitti_sceneflow(folder + "/00000" + std::to_string(i) + ".npz",
                              labeled_pair(256, first_seed + static_cast<std::uint64_t>(i)));
  }
}

// Weights and buffers of two model files: the largest absolute difference, and where it is.
struct WeightDifference {
  double value = 0;
  std::string name;
  double magnitude = 0;  // the largest absolute value of that tensor
};
std::ostream& operator<<(std::ostream& out, const WeightDifference& d) {
  return out << d.value << " (" << d.name << ", whose values reach " << d.magnitude << ")";
}

WeightDifference max_weight_difference(const std::string& a, const std::string& b) {
  nn::FlowNet3D ma = nn::load_model(a), mb = nn::load_model(b);
  WeightDifference worst;
  const auto note = [&worst](const std::string& name, const at::Tensor& x, const at::Tensor& y) {
    const double d = (x - y).abs().max().item<double>();
    if (d >= worst.value) worst = {d, name, x.abs().max().item<double>()};
  };
  const auto pa = ma->named_parameters(), pb = mb->named_parameters();
  for (const auto& item : pa) note(item.key(), item.value(), pb[item.key()]);
  const auto ba = ma->named_buffers(), bb = mb->named_buffers();
  for (const auto& item : ba) {
    if (item.value().is_floating_point()) note(item.key(), item.value(), bb[item.key()]);
  }
  return worst;
}

TEST(Cli, TrainOnTwoProcessesGivesTheWeightsOfOneProcessWithTheSameGlobalBatch) {
  const std::string dir = temp_dir("nproc");
  write_training_pairs(dir + "/data/train", 6, 40);
  for (const std::string objective : {"self_supervised", "mixed"}) {
    SCOPED_TRACE(objective);
    // In float64: in float32 the rounding differences of summing in another order (~1e-4 of a gradient after the
    // batch-norm backward passes) flip the sign of Adam's steps for gradients near zero, and the weights drift
    // apart by ~lr per step (docs/distributed.md has the measurement).
    const nlohmann::json config = {
        {"seed", 5},
        {"precision", "float64"},
        {"data",
         {{"train", {{{"path", dir + "/data/train"}, {"kind", "pairs"}, {"labels", objective == "mixed"}}}},
          {"num_points", 64},
          {"sampling", "random"},
          {"ground", "labels"},
          {"workers", 1},
          {"val_fraction", 0.34}}},
        {"model", nn::flownet3d_options_to_json(test::small_options().init_seed(3))},
        {"objective", {{"type", objective}, {"flip_prob", 0.5}}},
        {"optim", {{"lr", 1e-3}}},
        {"schedule", {{"steps", 4}, {"batch_size", 4}, {"log_every", 1}, {"val_every", 2}, {"checkpoint_every", 2}}}};
    const std::string cfg = dir + "/" + objective + ".json";
    std::ofstream(cfg) << config.dump(2);
    const std::string base = dir + "/" + objective;
    const auto train = [&](const std::string& out, const std::string& extra) {
      const CliRun r = run("--threads 1 train " + cfg + " --out " + base + "-" + out + " " + extra);
      EXPECT_EQ(r.code, 0) << r.output;
      return base + "-" + out + "/model-last.pt";
    };
    const std::string one = train("one", "");
    const std::string two = train("two", "--nproc 2");
    EXPECT_LE(max_weight_difference(one, two).value, 1e-5) << max_weight_difference(one, two);
    // Per-process batch-norm statistics change the result, which shows that the statistics are synchronised.
    const std::string local = train("local", "--nproc 2 --bn-stats local");
    EXPECT_GT(max_weight_difference(one, local).value, 1e-4);
    // Started on 2 processes, stopped, resumed on 1: the same run.
    train("mixed-world", "--nproc 2 --stop-at 2");
    const CliRun resumed = run("--threads 1 train --out " + base + "-mixed-world --resume");
    EXPECT_EQ(resumed.code, 0) << resumed.output;
    const WeightDifference resumed_difference = max_weight_difference(one, base + "-mixed-world/model-last.pt");
    EXPECT_LE(resumed_difference.value, 1e-5) << resumed_difference;
    // Rank 0 alone writes the run folder: one log, one start record per launch.
    std::ifstream log(base + "-two/log.jsonl");
    int starts = 0;
    for (std::string line; std::getline(log, line);) {
      const auto record = nlohmann::json::parse(line);
      if (record["type"] == "start") {
        ++starts;
        EXPECT_EQ(record["processes"], 2);
      }
      if (record["type"] == "train") {
        EXPECT_GT(record.value("allreduce_mb", 0.0), 0.0);
      }
    }
    EXPECT_EQ(starts, 1);
  }
  // A global batch that does not split evenly is refused before any step, naming the key.
  const CliRun odd = run("--threads 1 train " + dir + "/mixed.json --out " + dir + "/odd --nproc 3");
  EXPECT_NE(odd.code, 0);
  EXPECT_NE(odd.output.find("schedule.batch_size"), std::string::npos) << odd.output;
  EXPECT_EQ(std::count(odd.output.begin(), odd.output.end(), '\n'), 1) << odd.output;
}

TEST(Cli, AKilledRankStopsTheWholeRunWithAResumableCheckpoint) {
  const std::string dir = temp_dir("nproc_kill");
  write_training_pairs(dir + "/data/train", 4, 60);
  const nlohmann::json config = {
      {"seed", 1},
      {"data",
       {{"train", {{{"path", dir + "/data/train"}, {"kind", "pairs"}, {"labels", false}}}},
        {"num_points", 64},
        {"ground", "labels"},
        {"workers", 1},
        {"val_fraction", 0.0}}},
      {"model", nn::flownet3d_options_to_json(test::small_options().init_seed(3))},
      {"schedule",
       {{"steps", 100000}, {"batch_size", 2}, {"log_every", 10}, {"val_every", 0}, {"checkpoint_every", 5}}}};
  std::ofstream(dir + "/c.json") << config.dump(2);
  const std::string log = dir + "/launcher.txt";
  posix_spawn_file_actions_t files;
  posix_spawn_file_actions_init(&files);
  posix_spawn_file_actions_addopen(&files, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&files, 1, 2);
  std::vector<std::string> args = {SCENEFLOW_CLI_PATH, "--threads", "1",          "-q",      "train",
                                   dir + "/c.json",    "--out",     dir + "/run", "--nproc", "2"};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t launcher = 0;
  ASSERT_EQ(posix_spawn(&launcher, SCENEFLOW_CLI_PATH, &files, nullptr, argv.data(), environ), 0);
  posix_spawn_file_actions_destroy(&files);
  // Once a checkpoint exists, kill -9 one of the two ranks (the launcher's children).
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  std::vector<pid_t> ranks;
  while (std::chrono::steady_clock::now() < deadline) {
    std::ifstream children("/proc/" + std::to_string(launcher) + "/task/" + std::to_string(launcher) + "/children");
    ranks.clear();
    for (pid_t p = 0; children >> p;) ranks.push_back(p);
    if (ranks.size() == 2 && std::filesystem::exists(dir + "/run/checkpoint.pt")) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ASSERT_EQ(ranks.size(), 2u);
  ASSERT_EQ(::kill(ranks[1], SIGKILL), 0);
  // The launcher stops the other rank and exits 1 within seconds, naming the rank.
  int status = 0;
  pid_t done = 0;
  const auto killed_at = std::chrono::steady_clock::now();
  while ((done = ::waitpid(launcher, &status, WNOHANG)) == 0 &&
         std::chrono::steady_clock::now() - killed_at < std::chrono::seconds(60)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  if (done == 0) {
    ::kill(launcher, SIGKILL);
    ::waitpid(launcher, &status, 0);
    FAIL() << "the launcher did not stop within 60 s";
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - killed_at).count();
  EXPECT_LT(seconds, 20.0);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 1);
  std::ifstream in(log);
  const std::string output((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(output.find("rank 1 was killed by signal 9"), std::string::npos) << output;
  EXPECT_NE(output.find("continue with --resume"), std::string::npos) << output;
  for (const pid_t p : ranks) EXPECT_NE(::kill(p, 0), 0) << "rank process " << p << " still runs";
  // The checkpoint it names resumes, here on one process, to a finite step count.
  const CliRun resumed = run("--threads 1 -q train --out " + dir + "/run --resume --set schedule.steps=12");
  EXPECT_EQ(resumed.code, 0) << resumed.output;
}

}  // namespace
}  // namespace sceneflow
