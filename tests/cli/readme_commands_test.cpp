// The README's recommended commands, run as written on small fixtures of each layout: every row of its "Scene flow
// for your own LiDAR" table (between <!-- own-lidar:begin --> and <!-- own-lidar:end -->) must name a layout this
// file builds, and must write one finite flow per pair. On the street fixtures the world is static and the sensor
// drives 1 m forward per sweep, so every point's flow is known: (-1, 0, 0) m.

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "command_run.hpp"
#include "registration/street_fixture.hpp"
#include "sceneflow/io/arrays.hpp"
#include "sceneflow/io/npy.hpp"
#include "sceneflow/io/poses.hpp"
#include "sceneflow/io/raw_sweeps.hpp"

namespace sceneflow {
namespace {

namespace fs = std::filesystem;

constexpr float kSensorHeight = 1.73f;
constexpr int kSweeps = 3;

test::CommandRun run_cli(const std::string& args) {
  return test::run_command(std::string(SCENEFLOW_CLI_PATH) + " --quiet " + args);
}

fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::path(::testing::TempDir()) / ("sceneflow_readme_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

void write_text(const fs::path& path, const std::string& text) {
  fs::create_directories(path.parent_path());
  std::ofstream(path) << text;
}

// Sweep k of the street: its static surfaces and the road (z = 0 in the world), seen from the sensor at
// (k, 0, 1.73) m, each sweep sampling the surfaces afresh.
core::PointCloud street(int k) {
  const core::Points walls = test::street_world(100 + static_cast<std::uint64_t>(k));
  std::mt19937_64 rng(200 + static_cast<std::uint64_t>(k));
  std::uniform_real_distribution<float> along(-40.f, 40.f), across(-10.f, 10.f);
  const int road = 5000;
  std::vector<Eigen::Vector3f> kept;
  for (Eigen::Index i = 0; i < walls.rows() + road; ++i) {
    Eigen::Vector3f p = i < walls.rows() ? Eigen::Vector3f(walls.row(i).transpose())
                                         : Eigen::Vector3f(static_cast<float>(k) + along(rng), across(rng), 0.f);
    p -= Eigen::Vector3f(static_cast<float>(k), 0.f, kSensorHeight);
    if (std::abs(p.x()) <= 40.f) kept.push_back(p);
  }
  core::PointCloud cloud;
  cloud.xyz.resize(static_cast<Eigen::Index>(kept.size()), 3);
  for (std::size_t i = 0; i < kept.size(); ++i) cloud.xyz.row(static_cast<Eigen::Index>(i)) = kept[i].transpose();
  cloud.fields["intensity"] = std::vector<float>(kept.size(), 0.5f);
  return cloud;
}

std::string pose_line(const Eigen::Matrix4d& m) {
  std::ostringstream line;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) line << (r + c == 0 ? "" : " ") << m(r, c);
  return line.str();
}

Eigen::Matrix4d forward(double x) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m(0, 3) = x;
  return m;
}

// One layout's fixture: the positional inputs of its command and how many pairs it holds.
struct Fixture {
  std::vector<std::string> inputs;
  int pairs = 0;
  bool street = true;  ///< the flow is known: (-1, 0, 0) for every point
};

Fixture kitti_raw(const fs::path& dir) {
  const fs::path drive = dir / "2011_09_26" / "2011_09_26_drive_0001_sync";
  fs::create_directories(drive / "velodyne_points" / "data");
  std::string stamps;
  for (int k = 0; k < kSweeps; ++k) {
    io::write_kitti_bin((drive / "velodyne_points" / "data" / ("000000000" + std::to_string(k) + ".bin")).string(),
                        street(k));
    stamps += "2011-09-26 13:02:2" + std::to_string(5 + k) + ".000000000\n";
  }
  write_text(drive / "velodyne_points" / "timestamps.txt", stamps);
  return {{drive.string()}, kSweeps - 1};
}

Fixture kitti_odometry(const fs::path& dir) {
  const fs::path seq = dir / "sequences" / "04";
  fs::create_directories(seq / "velodyne");
  std::string poses, times;
  for (int k = 0; k < kSweeps; ++k) {
    io::write_kitti_bin((seq / "velodyne" / ("00000" + std::to_string(k) + ".bin")).string(), street(k));
    poses += pose_line(forward(k)) + "\n";  // camera = LiDAR here (Tr is the identity)
    times += std::to_string(0.1 * k) + "\n";
  }
  write_text(dir / "poses" / "04.txt", poses);
  write_text(seq / "calib.txt", "P0: 1 0 0 0 0 1 0 0 0 0 1 0\nTr: " + pose_line(Eigen::Matrix4d::Identity()) + "\n");
  write_text(seq / "times.txt", times);
  return {{seq.string()}, kSweeps - 1};
}

Fixture sweep_folder(const fs::path& dir) {
  const fs::path folder = dir / "sweeps";
  fs::create_directories(folder);
  for (int k = 0; k < kSweeps; ++k) io::write_kitti_bin((folder / ("00000" + std::to_string(k) + ".bin")).string(), street(k));
  return {{folder.string()}, kSweeps - 1};
}

Fixture sweep_pair(const fs::path& dir) {
  io::write_kitti_bin((dir / "t.bin").string(), street(0));
  io::write_kitti_bin((dir / "t1.bin").string(), street(1));
  return {{(dir / "t.bin").string(), (dir / "t1.bin").string()}, 1};
}

// A dataroot of one scene: LIDAR_TOP key frames 0.05 s apart, the LiDAR 1.73 m above the ego pose.
Fixture nuscenes(const fs::path& dir) {
  const fs::path root = dir / "nuscenes";
  fs::create_directories(root / "samples" / "LIDAR_TOP");
  nlohmann::json samples = nlohmann::json::array(), poses = nlohmann::json::array(), data = nlohmann::json::array();
  for (int k = 0; k < kSweeps; ++k) {
    const std::string n = std::to_string(k), file = "samples/LIDAR_TOP/k" + n + ".pcd.bin";
    io::write_nuscenes_bin((root / file).string(), street(k));
    samples.push_back({{"token", "s" + n}, {"scene_token", "sc"}});
    poses.push_back({{"token", "e" + n}, {"timestamp", 1000000 + 50000 * k}, {"translation", {k, 0, 0}},
                     {"rotation", {1, 0, 0, 0}}});
    data.push_back({{"token", "d" + n}, {"sample_token", "s" + n}, {"ego_pose_token", "e" + n},
                    {"calibrated_sensor_token", "cl"}, {"timestamp", 1000000 + 50000 * k}, {"filename", file},
                    {"is_key_frame", true}});
  }
  const fs::path tables = root / "v1.0-mini";
  write_text(tables / "scene.json", R"([{"token":"sc","name":"scene-0001","first_sample_token":"s0"}])");
  write_text(tables / "sample.json", samples.dump());
  write_text(tables / "sensor.json", R"([{"token":"lid","channel":"LIDAR_TOP","modality":"lidar"}])");
  write_text(tables / "calibrated_sensor.json",
             R"([{"token":"cl","sensor_token":"lid","translation":[0,0,1.73],"rotation":[1,0,0,0]}])");
  write_text(tables / "ego_pose.json", poses.dump());
  write_text(tables / "sample_data.json", data.dump());
  return {{root.string()}, kSweeps - 1};
}

// The io tests' Argoverse 2 log (two 6-point sweeps, poses, cuboids) with a map raster 0.3 m below its points, so
// that --ground map has the challenge's ground to read.
Fixture av2(const fs::path& dir) {
  const fs::path log = dir / "LOG_ID";
  fs::copy(fs::path(SCENEFLOW_SOURCE_DIR) / "tests" / "io" / "data" / "av2-log", log, fs::copy_options::recursive);
  fs::create_directories(log / "map");
  const int side = 100;  // 1 m pixels over the city square [50, 150) x [0, 100)
  io::write_npy((log / "map" / "log_ground_height_surface____PIT.npy").string(),
                io::NpyArray::from_vector(std::vector<float>(side * side, -0.2f), {side, side}));
  write_text(log / "map" / "log___img_Sim2_city.json", R"({"R": [1.0, 0.0, 0.0, 1.0], "t": [-50.0, 0.0], "s": 1.0})");
  return {{log.string()}, 1, false};
}

Fixture fixture_for(const std::string& row, const fs::path& dir) {
  fs::create_directories(dir);
  if (row.find("Argoverse 2") != std::string::npos) return av2(dir);
  if (row.find("nuScenes") != std::string::npos) return nuscenes(dir);
  if (row.find("KITTI raw") != std::string::npos) return kitti_raw(dir);
  if (row.find("KITTI odometry") != std::string::npos) return kitti_odometry(dir);
  if (row.find("folder") != std::string::npos) return sweep_folder(dir);
  if (row.find("pair") != std::string::npos) return sweep_pair(dir);
  return {};
}

struct Row {
  std::string label;
  std::string command;
};

std::vector<Row> readme_rows() {
  std::ifstream in(fs::path(SCENEFLOW_SOURCE_DIR) / "README.md");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto b = text.find("<!-- own-lidar:begin -->"), e = text.find("<!-- own-lidar:end -->");
  std::vector<Row> rows;
  if (b == std::string::npos || e == std::string::npos) return rows;
  std::istringstream table(text.substr(b, e - b));
  for (std::string line; std::getline(table, line);) {
    const auto tick = line.find("`sceneflow ");
    if (line.rfind("| ", 0) != 0 || tick == std::string::npos) continue;
    const auto end = line.find('`', tick + 1);
    rows.push_back({line.substr(2, line.find(" | ") - 2), line.substr(tick + 1, end - tick - 1)});
  }
  return rows;
}

std::vector<std::string> words(const std::string& s) {
  std::istringstream in(s);
  std::vector<std::string> out;
  for (std::string w; in >> w;) out.push_back(w);
  return out;
}

TEST(ReadmeCommands, EveryRecommendedCommandRunsOnItsLayout) {
  const std::vector<Row> rows = readme_rows();
  ASSERT_GE(rows.size(), 4u) << "README.md: no own-lidar table between its markers";
  int index = 0;
  for (const Row& row : rows) {
    SCOPED_TRACE(row.label + ": " + row.command);
    const fs::path dir = fresh_dir(std::to_string(index++));
    const Fixture fixture = fixture_for(row.label, dir / "in");
    ASSERT_GT(fixture.pairs, 0) << "no fixture for the README row '" << row.label << "'";
    // The command with its inputs and its -o replaced by the fixture's.
    const std::vector<std::string> w = words(row.command);
    ASSERT_GE(w.size(), 3u);
    ASSERT_EQ(w[0], "sceneflow");
    std::size_t first_option = 2;
    while (first_option < w.size() && w[first_option][0] != '-') ++first_option;
    ASSERT_EQ(first_option - 2, fixture.inputs.size()) << "inputs of the command";
    std::string args = w[1];
    for (const std::string& input : fixture.inputs) args += " " + input;
    const fs::path out = dir / "out";
    bool single_file = false;
    for (std::size_t i = first_option; i < w.size(); ++i) {
      if ((w[i] == "-o" || w[i] == "--out") && i + 1 < w.size()) {
        single_file = w[i + 1].size() > 4 && w[i + 1].substr(w[i + 1].size() - 4) == ".npy";
        fs::create_directories(out);
        args += " -o " + (single_file ? (out / "flow.npy").string() : out.string());
        ++i;
      } else {
        args += " " + w[i];
      }
    }
    const test::CommandRun r = run_cli(args);
    ASSERT_EQ(r.code, 0) << r.output;
    std::vector<fs::path> flows;
    for (const auto& entry : fs::recursive_directory_iterator(out)) {
      if (entry.path().extension() == ".npy") flows.push_back(entry.path());
    }
    ASSERT_EQ(static_cast<int>(flows.size()), fixture.pairs) << r.output;
    for (const fs::path& file : flows) {
      const core::Points flow = io::points_from_array(io::read_npy(file.string()), file.string(), "flow");
      ASSERT_GT(flow.rows(), 0);
      ASSERT_TRUE(flow.allFinite()) << file;
      EXPECT_TRUE(fs::exists(fs::path(file).replace_extension(".ego.json"))) << file;
      if (!fixture.street) continue;
      std::vector<float> error(static_cast<std::size_t>(flow.rows()));
      for (Eigen::Index i = 0; i < flow.rows(); ++i) {
        error[static_cast<std::size_t>(i)] = (flow.row(i) - Eigen::RowVector3f(-1.f, 0.f, 0.f)).norm();
      }
      std::sort(error.begin(), error.end());
      EXPECT_LT(error[error.size() / 2], 0.02f) << file << ": median error against the known flow";
      EXPECT_LT(error[error.size() * 9 / 10], 0.1f) << file << ": 90th percentile";
    }
  }
}

// README step 3 of "Training on your own unlabeled data": the template config trains from the shipped label-free
// model on a folder of sweeps, with no label, and keeps the model of every kept step.
TEST(ReadmeCommands, TheTrainingTemplateTrainsOnUnlabeledSweeps) {
  const fs::path dir = fresh_dir("train");
  const Fixture sweeps = sweep_folder(dir);
  const fs::path src(SCENEFLOW_SOURCE_DIR);
  const test::CommandRun r = run_cli("train " + (src / "configs/train/selfsup-own-logs.json").string() +
                        " --set data.train.0.path=" + sweeps.inputs[0] + " --set data.val.0.path=" + sweeps.inputs[0] +
                        " --set schedule.steps=2 --set schedule.val_every=2 --set schedule.checkpoint_every=2"
                        " --set schedule.keep_every=2 --set schedule.log_every=1 --set schedule.batch_size=2 --init " +
                        (src / "models/flownet3d-kitti-residual-label-free.pt").string() + " -o " +
                        (dir / "run").string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(fs::exists(dir / "run" / "model-2.pt")) << r.output;
  std::ifstream log(dir / "run" / "log.jsonl");
  int train_records = 0;
  for (std::string line; std::getline(log, line);) {
    const nlohmann::json record = nlohmann::json::parse(line);
    if (record.value("type", "") != "train") continue;
    ++train_records;
    ASSERT_TRUE(record.contains("loss")) << line;
    EXPECT_TRUE(std::isfinite(record["loss"].get<double>())) << line;
  }
  EXPECT_GE(train_records, 1);
}

}  // namespace
}  // namespace sceneflow
