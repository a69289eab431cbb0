#include "sceneflow/io/sweep_log.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "io_test_support.hpp"
#include "sceneflow/io/cloud_file.hpp"
#include "sceneflow/io/npy.hpp"
#include "sceneflow/io/poses.hpp"
#include "sceneflow/io/raw_sweeps.hpp"

namespace sceneflow::io {
namespace {

namespace fs = std::filesystem;

core::PointCloud sweep(std::uint32_t seed) {
  core::PointCloud c;
  c.xyz = testing::random_points(30 + seed, seed);
  c.fields["intensity"] = testing::random_values(30 + seed, seed + 100, 0.0f, 1.0f);
  return c;
}

Eigen::Matrix4d rigid(double yaw, double x, double y, double z) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  m.topRightCorner<3, 1>() = Eigen::Vector3d(x, y, z);
  return m;
}

std::string pose_line(const Eigen::Matrix4d& m) {
  std::string line;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) line += (line.empty() ? "" : " ") + std::to_string(m(r, c));
  return line;
}

// `f` must throw E with a one-line message that contains every phrase.
template <typename E, typename F>
void expect_error_mentions(F f, const std::vector<std::string>& phrases) {
  try {
    f();
    ADD_FAILURE() << "no error thrown";
  } catch (const E& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
    for (const std::string& p : phrases) EXPECT_NE(what.find(p), std::string::npos) << "'" << p << "' missing from: " << what;
  }
}

void expect_near(const Eigen::Matrix4d& a, const Eigen::Matrix4d& b, double tol) {
  EXPECT_LT((a - b).cwiseAbs().maxCoeff(), tol) << "got\n" << a << "\nexpected\n" << b;
}

TEST(SweepLog, NamesAndParsesFormats) {
  EXPECT_EQ(parse_log_format("av2", "--format"), LogFormat::kAv2);
  EXPECT_EQ(to_string(parse_log_format("nuscenes", "--format")), "nuscenes");
  EXPECT_EQ(to_string(LogFormat::kKitti), "kitti");
  EXPECT_EQ(to_string(LogFormat::kSweeps), "sweeps");
  expect_error_mentions<core::Error>([] { parse_log_format("waymo", "--format"); }, {"--format", "waymo"});
}

TEST(SweepLog, RecognisesLayouts) {
  testing::TempDir dir;
  const fs::path root(dir.path());
  fs::create_directories(root / "av2log" / "sensors" / "lidar");
  fs::create_directories(root / "odometry" / "velodyne");
  fs::create_directories(root / "raw" / "velodyne_points" / "data");
  fs::create_directories(root / "nus" / "v1.0-mini");
  testing::write_text((root / "nus" / "v1.0-mini" / "sample_data.json").string(), "[]");
  fs::create_directories(root / "pairs");
  EXPECT_EQ(detect_log_format((root / "av2log").string()), LogFormat::kAv2);
  EXPECT_EQ(detect_log_format((root / "odometry").string()), LogFormat::kKitti);
  EXPECT_EQ(detect_log_format((root / "raw").string()), LogFormat::kKitti);
  EXPECT_EQ(detect_log_format((root / "nus").string()), LogFormat::kNuscenes);
  EXPECT_EQ(detect_log_format((root / "nus" / "v1.0-mini").string()), LogFormat::kNuscenes);
  EXPECT_FALSE(detect_log_format((root / "pairs").string()).has_value());
}

// A KITTI odometry sequence: the poses are camera 0's, and calib.txt's Tr maps LiDAR to camera coordinates, so the
// LiDAR's motion is Tr⁻¹·P1⁻¹·P0·Tr (computed here with general matrix inverses).
TEST(SweepLog, KittiOdometryMapsCameraPosesToTheLidar) {
  testing::TempDir dir;
  const fs::path seq = fs::path(dir.path()) / "sequences" / "04";
  fs::create_directories(seq / "velodyne");
  for (std::uint32_t i = 0; i < 3; ++i) write_kitti_bin((seq / "velodyne" / ("00000" + std::to_string(i) + ".bin")).string(), sweep(i));
  const Eigen::Matrix4d p0 = rigid(0.0, 0, 0, 0), p1 = rigid(0.05, 0.1, 0.0, 1.2), p2 = rigid(0.1, 0.2, 0.0, 2.5);
  fs::create_directories(fs::path(dir.path()) / "poses");
  testing::write_text((fs::path(dir.path()) / "poses" / "04.txt").string(),
                      pose_line(p0) + "\n" + pose_line(p1) + "\n" + pose_line(p2) + "\n");
  // Camera looks along the LiDAR's x axis: cam x = -velo y, cam y = -velo z, cam z = velo x; plus an offset.
  Eigen::Matrix4d tr = Eigen::Matrix4d::Identity();
  tr.topLeftCorner<3, 3>() << 0, -1, 0, 0, 0, -1, 1, 0, 0;
  tr.topRightCorner<3, 1>() << -0.004, -0.076, -0.27;
  testing::write_text((seq / "calib.txt").string(), "P0: 1 0 0 0 0 1 0 0 0 0 1 0\nTr: " + pose_line(tr) + "\n");
  testing::write_text((seq / "times.txt").string(), "0.000000e+00\n1.036000e-01\n2.073000e-01\n");

  const SweepLog log(seq.string(), LogFormat::kKitti);
  ASSERT_EQ(log.size(), 3);
  EXPECT_TRUE(log.has_poses());
  EXPECT_EQ(log.sweeps()[1].name, "000001");
  const core::FramePair pair = log.pair(1);
  EXPECT_TRUE(testing::same_points(pair.pos1, sweep(1).xyz));
  EXPECT_TRUE(testing::same_points(pair.pos2, sweep(2).xyz));
  ASSERT_TRUE(pair.ego_motion.has_value());
  expect_near(*pair.ego_motion, tr.inverse() * p2.inverse() * p1 * tr, 1e-5);
  // Moving 1.3 m forward along the camera's z (the LiDAR's x): static points come 1.3 m closer in x (roughly).
  EXPECT_NEAR((*pair.ego_motion)(0, 3), -1.3, 0.15);
  ASSERT_TRUE(pair.dt.has_value());
  EXPECT_NEAR(*pair.dt, 0.1037, 1e-9);
  EXPECT_FALSE(pair.flow.has_value());
}

TEST(SweepLog, KittiOdometryWithoutPosesSaysSo) {
  testing::TempDir dir;
  fs::create_directories(fs::path(dir.path()) / "velodyne");
  for (std::uint32_t i = 0; i < 2; ++i) write_kitti_bin(dir.file("velodyne/00000" + std::to_string(i) + ".bin"), sweep(i));
  const SweepLog log(dir.path(), LogFormat::kKitti);
  EXPECT_FALSE(log.has_poses());
  ASSERT_EQ(log.notes().size(), 1u);
  EXPECT_NE(log.notes()[0].find("no poses"), std::string::npos);
  EXPECT_FALSE(log.pair(0).ego_motion.has_value());
}

// A KITTI raw drive: GPS/IMU readings 1e-5° of longitude apart at 49° N are 111319.49 · cos 49° · 1e-5 = 0.73032 m
// apart (the devkit's Mercator scale); heading north (yaw 90°), moving east puts static points 0.73 m further along
// the sensor's +y. The IMU-to-LiDAR calibration is a pure offset here, which a translation does not change.
TEST(SweepLog, KittiRawTurnsOxtsIntoLidarMotion) {
  testing::TempDir dir;
  const fs::path drive = fs::path(dir.path()) / "2011_09_26" / "2011_09_26_drive_0001_sync";
  fs::create_directories(drive / "velodyne_points" / "data");
  fs::create_directories(drive / "oxts" / "data");
  for (std::uint32_t i = 0; i < 2; ++i) {
    write_kitti_bin((drive / "velodyne_points" / "data" / ("000000000" + std::to_string(i) + ".bin")).string(), sweep(i));
  }
  const double pi = 3.14159265358979323846;
  const char* rest = " 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 4 10 4 4 0\n";
  testing::write_text((drive / "oxts" / "data" / "0000000000.txt").string(),
                      "49.0 8.4 112.0 0 0 " + std::to_string(pi / 2) + rest);
  testing::write_text((drive / "oxts" / "data" / "0000000001.txt").string(),
                      "49.0 8.40001 112.05 0 0 " + std::to_string(pi / 2) + rest);
  testing::write_text((drive / "velodyne_points" / "timestamps.txt").string(),
                      "2011-09-26 13:02:25.964389445\n2011-09-26 13:02:26.067888927\n");
  testing::write_text((fs::path(dir.path()) / "2011_09_26" / "calib_imu_to_velo.txt").string(),
                      "calib_time: 25-May-2012 16:47:16\nR: 1 0 0 0 1 0 0 0 1\nT: -0.81 0.32 -0.8\n");
  const SweepLog log(drive.string(), LogFormat::kKitti);
  ASSERT_EQ(log.size(), 2);
  const core::FramePair pair = log.pair(0);
  ASSERT_TRUE(pair.ego_motion.has_value());
  const double east = 6378137.0 * pi / 180.0 * std::cos(49.0 * pi / 180.0) * 1e-5;
  EXPECT_NEAR(east, 0.73032, 1e-4);
  expect_near(*pair.ego_motion, rigid(0.0, 0.0, east, -0.05), 1e-6);
  ASSERT_TRUE(pair.dt.has_value());
  EXPECT_NEAR(*pair.dt, 0.103499482, 1e-9);
}

TEST(SweepLog, KittiRawWithoutCalibrationHasNoPoses) {
  testing::TempDir dir;
  const fs::path drive(dir.path());
  fs::create_directories(drive / "velodyne_points" / "data");
  fs::create_directories(drive / "oxts" / "data");
  for (std::uint32_t i = 0; i < 2; ++i) {
    write_kitti_bin((drive / "velodyne_points" / "data" / ("000000000" + std::to_string(i) + ".bin")).string(), sweep(i));
    testing::write_text((drive / "oxts" / "data" / ("000000000" + std::to_string(i) + ".txt")).string(), "49 8 100 0 0 0\n");
  }
  const SweepLog log(drive.string(), LogFormat::kKitti);
  EXPECT_FALSE(log.has_poses());
  ASSERT_FALSE(log.notes().empty());
  EXPECT_NE(log.notes()[0].find("calib_imu_to_velo.txt"), std::string::npos);
}

// A raw drive with the given timestamps.txt, two sweeps and no oxts (fuzz_kitti_log findings).
fs::path kitti_raw_drive(const testing::TempDir& dir, const std::string& timestamps) {
  const fs::path drive(dir.path());
  fs::create_directories(drive / "velodyne_points" / "data");
  for (std::uint32_t i = 0; i < 2; ++i) {
    write_kitti_bin((drive / "velodyne_points" / "data" / ("000000000" + std::to_string(i) + ".bin")).string(), sweep(i));
  }
  testing::write_text((drive / "velodyne_points" / "timestamps.txt").string(), timestamps);
  return drive;
}

// Year 722011 is beyond int64 nanoseconds since 1970 (1677-09-21 .. 2262-04-11): an error naming the line, not an
// overflow (fuzz_kitti_log).
TEST(SweepLog, KittiRawTimestampBeyondTheNanosecondRangeIsAnError) {
  testing::TempDir dir;
  const fs::path drive =
      kitti_raw_drive(dir, "2011-09-26 13:02:25.964389445\n722011-09-26 13:02:26.067888927\n");
  expect_error_mentions<core::FileError>([&] { SweepLog(drive.string(), LogFormat::kKitti); },
                                         {"timestamps.txt", "line 2", "722011-09-26"});
  testing::write_text((drive / "velodyne_points" / "timestamps.txt").string(),
                      "1677-09-26 13:02:25.964389445\n2011-09-26 13:02:26.067888927\n");
  expect_error_mentions<core::FileError>([&] { SweepLog(drive.string(), LogFormat::kKitti); },
                                         {"timestamps.txt", "line 1"});
  testing::write_text((drive / "velodyne_points" / "timestamps.txt").string(),
                      "1678-01-01 00:00:00.000000000\n2261-12-31 23:59:59.500000000\n");
  const SweepLog log(drive.string(), LogFormat::kKitti);
  ASSERT_TRUE(log.sweeps()[0].timestamp_ns && log.sweeps()[1].timestamp_ns);
  EXPECT_EQ(*log.sweeps()[0].timestamp_ns, -9214560000LL * 1000000000LL);
  EXPECT_EQ(*log.sweeps()[1].timestamp_ns, 9214646399LL * 1000000000LL + 500000000LL);
}

// Latitude was range-checked but longitude was not: 1e308° east put an infinite x into the pose (and NaN into the
// ego motion).
TEST(SweepLog, KittiRawLongitudeOutOfRangeIsAnError) {
  testing::TempDir dir;
  const fs::path drive = kitti_raw_drive(dir, "2011-09-26 13:02:25.964389445\n2011-09-26 13:02:26.067888927\n");
  fs::create_directories(drive / "oxts" / "data");
  testing::write_text((drive / "oxts" / "data" / "0000000000.txt").string(), "49.0 8.4 112.0 0 0 0\n");
  testing::write_text((drive / "oxts" / "data" / "0000000001.txt").string(), "49.0 1e308 112.0 0 0 0\n");
  testing::write_text((drive / "calib_imu_to_velo.txt").string(), "R: 1 0 0 0 1 0 0 0 1\nT: -0.81 0.32 -0.8\n");
  expect_error_mentions<core::FileError>([&] { SweepLog(drive.string(), LogFormat::kKitti); },
                                         {"0000000001.txt", "longitude out of range"});
  testing::write_text((drive / "oxts" / "data" / "0000000001.txt").string(), "49.0 -180 112.0 0 0 0\n");
  const SweepLog log(drive.string(), LogFormat::kKitti);
  ASSERT_TRUE(log.pair(0).ego_motion.has_value());
  EXPECT_TRUE(log.pair(0).ego_motion->allFinite());
}

// Times 1e10 s apart are 1e19 ns apart, more than int64 holds: dt is still exact, not a wrapped negative.
TEST(SweepLog, DtOfTimesFurtherApartThanInt64Nanoseconds) {
  testing::TempDir dir;
  write_cloud(dir.file("a.bin"), sweep(0));
  write_cloud(dir.file("b.bin"), sweep(1));
  testing::write_text(dir.file("times.txt"), "-5000000000\n5000000000\n");
  const SweepLog log(dir.path(), LogFormat::kSweeps);
  const core::FramePair pair = log.pair(0);
  ASSERT_TRUE(pair.dt.has_value());
  EXPECT_NEAR(*pair.dt, 1e10, 1e-3);
}

TEST(SweepLog, PlainSweepsWithPosesAndTimes) {
  testing::TempDir dir;
  write_cloud(dir.file("a.ply"), sweep(0));
  write_cloud(dir.file("b.pcd"), sweep(1));
  write_cloud(dir.file("c.bin"), sweep(2));
  const Eigen::Matrix4d p0 = rigid(0.0, 0, 0, 0), p1 = rigid(0.02, 1.0, 0.1, 0), p2 = rigid(0.04, 2.0, 0.3, 0);
  write_poses(dir.file("poses.txt"), {p0, p1, p2});
  testing::write_text(dir.file("times.txt"), "10.0\n10.05\n10.1\n");
  const SweepLog log(dir.path(), LogFormat::kSweeps);
  ASSERT_EQ(log.size(), 3);
  EXPECT_EQ(log.sweeps()[2].name, "c");
  const core::FramePair pair = log.pair(0);
  EXPECT_TRUE(testing::same_points(pair.pos1, sweep(0).xyz));
  ASSERT_TRUE(pair.ego_motion.has_value());
  expect_near(*pair.ego_motion, p1.inverse() * p0, 1e-9);
  EXPECT_NEAR(*pair.dt, 0.05, 1e-9);
}

TEST(SweepLog, BadIndexFilesAreOneLineErrorsNamingTheFile) {
  testing::TempDir dir;
  write_cloud(dir.file("a.ply"), sweep(0));
  write_cloud(dir.file("b.ply"), sweep(1));
  write_poses(dir.file("poses.txt"), {rigid(0, 0, 0, 0)});
  expect_error_mentions<core::FileError>([&] { SweepLog(dir.path(), LogFormat::kSweeps); },
                                                  {"poses.txt", "1 poses for 2 sweeps"});
  fs::remove(dir.file("poses.txt"));
  testing::write_text(dir.file("times.txt"), "1.0\n0.5\n");
  expect_error_mentions<core::FileError>([&] { SweepLog(dir.path(), LogFormat::kSweeps); },
                                                  {"b.ply", "not after"});
  testing::write_text(dir.file("times.txt"), "1.0\nsoon\n");
  expect_error_mentions<core::FileError>([&] { SweepLog(dir.path(), LogFormat::kSweeps); },
                                                  {"times.txt", "line 2", "soon"});
  fs::remove(dir.file("times.txt"));
  fs::remove(dir.file("b.ply"));
  expect_error_mentions<core::FileError>([&] { SweepLog(dir.path(), LogFormat::kSweeps); },
                                                  {"at least 2"});
  expect_error_mentions<core::FileError>([&] { SweepLog(dir.file("nothing"), LogFormat::kKitti); },
                                                  {"nothing", "no such folder"});
  expect_error_mentions<core::FileError>([&] { SweepLog(dir.path(), LogFormat::kKitti); },
                                                  {"not a KITTI log"});
}

// A nuScenes dataroot built by hand: two scenes, LIDAR_TOP key frames and sweeps (one listed but not on disk), a
// camera record to be ignored; world_from_lidar = ego_pose · calibrated_sensor.
class NuscenesLog : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::path(dir_.path()) / "nuscenes";
    const fs::path tables = root_ / "v1.0-mini";
    fs::create_directories(tables);
    fs::create_directories(root_ / "samples" / "LIDAR_TOP");
    fs::create_directories(root_ / "sweeps" / "LIDAR_TOP");
    write_nuscenes_bin((root_ / "samples" / "LIDAR_TOP" / "k0.pcd.bin").string(), sweep(0));
    write_nuscenes_bin((root_ / "sweeps" / "LIDAR_TOP" / "s1.pcd.bin").string(), sweep(1));
    write_nuscenes_bin((root_ / "samples" / "LIDAR_TOP" / "k2.pcd.bin").string(), sweep(2));
    write_nuscenes_bin((root_ / "samples" / "LIDAR_TOP" / "other.pcd.bin").string(), sweep(3));
    write_nuscenes_bin((root_ / "samples" / "LIDAR_TOP" / "other2.pcd.bin").string(), sweep(4));
    auto text = [&](const char* name, const std::string& json) { testing::write_text((tables / name).string(), json); };
    text("scene.json", R"([{"token":"sc1","name":"scene-0001","first_sample_token":"a"},
                          {"token":"sc2","name":"scene-0002","first_sample_token":"c"}])");
    text("sample.json", R"([{"token":"a","scene_token":"sc1"},{"token":"b","scene_token":"sc1"},
                           {"token":"c","scene_token":"sc2"}])");
    text("sensor.json", R"([{"token":"lid","channel":"LIDAR_TOP","modality":"lidar"},
                           {"token":"cam","channel":"CAM_FRONT","modality":"camera"}])");
    // LiDAR mounted 1.8 m up, 0.9 m forward, turned 90° about z: quaternion (cos 45°, 0, 0, sin 45°).
    text("calibrated_sensor.json", R"([{"token":"cl","sensor_token":"lid","translation":[0.9,0,1.8],
                                        "rotation":[0.7071067811865476,0,0,0.7071067811865476]},
                                       {"token":"cc","sensor_token":"cam","translation":[1,0,1.5],"rotation":[1,0,0,0]}])");
    const double s = std::sin(0.05), c = std::cos(0.05);
    text("ego_pose.json", R"([{"token":"e0","timestamp":1000000,"translation":[100,200,0],"rotation":[1,0,0,0]},
                             {"token":"e1","timestamp":1050000,"translation":[101,200,0],"rotation":[1,0,0,0]},
                             {"token":"e2","timestamp":1100000,"translation":[102,200.1,0],"rotation":[)" +
                                 std::to_string(c) + ",0,0," + std::to_string(s) + R"(]},
                             {"token":"e3","timestamp":1150000,"translation":[103,200,0],"rotation":[1,0,0,0]},
                             {"token":"e9","timestamp":1000000,"translation":[0,0,0],"rotation":[1,0,0,0]}])");
    text("sample_data.json", R"([
      {"token":"d2","sample_token":"b","ego_pose_token":"e2","calibrated_sensor_token":"cl","timestamp":1100000,
       "filename":"samples/LIDAR_TOP/k2.pcd.bin","is_key_frame":true},
      {"token":"d0","sample_token":"a","ego_pose_token":"e0","calibrated_sensor_token":"cl","timestamp":1000000,
       "filename":"samples/LIDAR_TOP/k0.pcd.bin","is_key_frame":true},
      {"token":"d1","sample_token":"b","ego_pose_token":"e1","calibrated_sensor_token":"cl","timestamp":1050000,
       "filename":"sweeps/LIDAR_TOP/s1.pcd.bin","is_key_frame":false},
      {"token":"d3","sample_token":"b","ego_pose_token":"e3","calibrated_sensor_token":"cl","timestamp":1150000,
       "filename":"sweeps/LIDAR_TOP/missing.pcd.bin","is_key_frame":false},
      {"token":"dc","sample_token":"a","ego_pose_token":"e0","calibrated_sensor_token":"cc","timestamp":1000001,
       "filename":"samples/CAM_FRONT/x.jpg","is_key_frame":true},
      {"token":"o1","sample_token":"c","ego_pose_token":"e9","calibrated_sensor_token":"cl","timestamp":1000000,
       "filename":"samples/LIDAR_TOP/other.pcd.bin","is_key_frame":true},
      {"token":"o2","sample_token":"c","ego_pose_token":"e9","calibrated_sensor_token":"cl","timestamp":1050000,
       "filename":"samples/LIDAR_TOP/other2.pcd.bin","is_key_frame":true}])");
  }

  testing::TempDir dir_;
  fs::path root_;
};

TEST_F(NuscenesLog, ReadsOneSceneInTimeOrderWithLidarPoses) {
  EXPECT_EQ(nuscenes_scenes(root_.string()), (std::vector<std::string>{"scene-0001", "scene-0002"}));
  const SweepLog log(root_.string(), LogFormat::kNuscenes, {}, "scene-0001");
  ASSERT_EQ(log.size(), 3);
  EXPECT_EQ(log.sweeps()[0].name, "k0");
  EXPECT_EQ(log.sweeps()[1].name, "s1");
  EXPECT_EQ(log.sweeps()[2].name, "k2");
  ASSERT_EQ(log.notes().size(), 1u);
  EXPECT_NE(log.notes()[0].find("1 LIDAR_TOP sweeps"), std::string::npos);
  const Eigen::Matrix4d lidar = rigid(3.14159265358979323846 / 2, 0.9, 0, 1.8);
  const core::FramePair pair = log.pair(1);
  EXPECT_TRUE(testing::same_points(pair.pos1, sweep(1).xyz));
  EXPECT_TRUE(testing::same_points(pair.pos2, sweep(2).xyz));
  ASSERT_TRUE(pair.ego_motion.has_value());
  const Eigen::Matrix4d expected = (rigid(0.1, 102, 200.1, 0) * lidar).inverse() * (rigid(0.0, 101, 200, 0) * lidar);
  expect_near(*pair.ego_motion, expected, 1e-6);
  EXPECT_NEAR(*pair.dt, 0.05, 1e-12);
  // The table folder itself is a log too; the other scene is its own log.
  EXPECT_EQ(SweepLog((root_ / "v1.0-mini").string(), LogFormat::kNuscenes, {}, "scene-0001").size(), 3);
  EXPECT_EQ(SweepLog(root_.string(), LogFormat::kNuscenes, {}, "scene-0002").size(), 2);
}

// Quaternions are normalised however they are scaled: components of 1e200 give the same rotation as 0.707.
TEST_F(NuscenesLog, HugeQuaternionComponentsStillGiveTheRotation) {
  const core::FramePair before = SweepLog(root_.string(), LogFormat::kNuscenes, {}, "scene-0001").pair(1);
  testing::write_text((root_ / "v1.0-mini" / "calibrated_sensor.json").string(),
                      R"([{"token":"cl","sensor_token":"lid","translation":[0.9,0,1.8],"rotation":[1e200,0,0,1e200]},
                          {"token":"cc","sensor_token":"cam","translation":[1,0,1.5],"rotation":[1,0,0,0]}])");
  const core::FramePair after = SweepLog(root_.string(), LogFormat::kNuscenes, {}, "scene-0001").pair(1);
  ASSERT_TRUE(before.ego_motion && after.ego_motion);
  expect_near(*after.ego_motion, *before.ego_motion, 1e-9);
}

TEST_F(NuscenesLog, SceneMustBeNamedWhenThereAreSeveral) {
  expect_error_mentions<core::FileError>([&] { SweepLog(root_.string(), LogFormat::kNuscenes); },
                                                  {"scene.json", "2 scenes", "scene-0001"});
  expect_error_mentions<core::FileError>(
      [&] { SweepLog(root_.string(), LogFormat::kNuscenes, {}, "scene-9999"); }, {"no scene 'scene-9999'"});
}

TEST_F(NuscenesLog, MalformedTablesNameTheFile) {
  testing::write_text((root_ / "v1.0-mini" / "ego_pose.json").string(), R"([{"token":"e0","translation":[1,2]}])");
  expect_error_mentions<core::FileError>(
      [&] { SweepLog(root_.string(), LogFormat::kNuscenes, {}, "scene-0001"); }, {"ego_pose.json", "translation"});
  testing::write_text((root_ / "v1.0-mini" / "sample.json").string(), "[{\"token\": ");
  expect_error_mentions<core::FileError>(
      [&] { SweepLog(root_.string(), LogFormat::kNuscenes, {}, "scene-0001"); }, {"sample.json", "invalid JSON"});
}

// nuScenes timestamps are microseconds, kept as int64 nanoseconds: one beyond ±9.2e15 µs (or an unsigned one
// beyond int64) is an error naming the table, not an overflow.
TEST_F(NuscenesLog, TimestampBeyondInt64NanosecondsIsAnError) {
  for (const char* stamp : {"9300000000000000", "-9300000000000000", "18446744073709551615"}) {
    testing::write_text((root_ / "v1.0-mini" / "sample_data.json").string(), std::string(R"([
      {"token":"d0","sample_token":"a","ego_pose_token":"e0","calibrated_sensor_token":"cl","timestamp":)") + stamp +
                                                                             R"(,
       "filename":"samples/LIDAR_TOP/k0.pcd.bin","is_key_frame":true},
      {"token":"d1","sample_token":"b","ego_pose_token":"e1","calibrated_sensor_token":"cl","timestamp":1050000,
       "filename":"sweeps/LIDAR_TOP/s1.pcd.bin","is_key_frame":false}])");
    expect_error_mentions<core::FileError>(
        [&] { SweepLog(root_.string(), LogFormat::kNuscenes, {}, "scene-0001"); },
        {"sample_data.json", "'timestamp' " + std::string(stamp), "out of range"});
  }
}

// The Argoverse 2 log of tests/io/data/av2-log, written by an independent Feather writer
// (tests/io/data/write_av2_fixture.mjs): float16 sweeps, city-from-ego poses, two cuboids.
TEST(SweepLog, Av2LogGivesPosesAndCuboidFlow) {
  const fs::path log_dir = fs::path(SCENEFLOW_IO_DATA_DIR) / "av2-log";
  EXPECT_EQ(detect_log_format(log_dir.string()), LogFormat::kAv2);
  const SweepLog log(log_dir.string(), LogFormat::kAv2);
  ASSERT_EQ(log.size(), 2);
  EXPECT_EQ(log.sweeps()[0].name, "1000000000");
  EXPECT_EQ(log.sweeps()[1].timestamp_ns, 1100000000);
  EXPECT_TRUE(log.has_poses());
  const core::PointCloud first = log.sweep(0);
  ASSERT_EQ(first.size(), 6);
  EXPECT_EQ(first.xyz(3, 0), 7.0625f);
  EXPECT_EQ(first.xyz(5, 1), -3.0f);
  EXPECT_EQ(first.fields.at("intensity"), (std::vector<float>{1, 2, 3, 4, 5, 6}));
  EXPECT_EQ(first.fields.at("ring")[5], 5.0f);
  EXPECT_FLOAT_EQ(first.fields.at("time")[2], 2e-6f);

  const core::FramePair pair = log.pair(0);
  ASSERT_TRUE(pair.ego_motion && pair.dt && pair.flow);
  EXPECT_NEAR(*pair.dt, 0.1, 1e-12);
  const Eigen::Matrix4d ego = rigid(0.1, 101, 50.2, 0).inverse() * rigid(0.0, 100, 50, 0);
  expect_near(*pair.ego_motion, ego, 1e-9);
  const Eigen::Matrix4d car = rigid(0.02, 5.8, 1.9, 0.5) * rigid(0.0, 5, 2, 0.5).inverse();
  const std::vector<std::int32_t> in_car = {0, 1, 1, 1, 0, 0};  // 7.0625 is inside the 0.1 m margin, 7.25 is not
  for (Eigen::Index i = 0; i < 6; ++i) {
    const Eigen::Vector4d p(pair.pos1(i, 0), pair.pos1(i, 1), pair.pos1(i, 2), 1.0);
    const Eigen::Vector4d moved = (in_car[static_cast<std::size_t>(i)] ? car : ego) * p;
    for (int c = 0; c < 3; ++c) EXPECT_NEAR((*pair.flow)(i, c), moved(c) - p(c), 1e-5) << "point " << i;
  }
  EXPECT_EQ(pair.labels.at("valid"), (std::vector<std::int32_t>{1, 1, 1, 1, 1, 0}));  // the pedestrian's track ends
  EXPECT_EQ(pair.labels.at("foreground"), (std::vector<std::int32_t>{0, 1, 1, 1, 0, 1}));
  EXPECT_EQ(pair.labels.at("object_id"), (std::vector<std::int32_t>{0, 1, 1, 1, 0, 2}));
  // REGULAR_VEHICLE and PEDESTRIAN are categories 18 and 16 of the alphabetical list; -1 outside every cuboid.
  EXPECT_EQ(pair.labels.at("av2_category"), (std::vector<std::int32_t>{-1, 18, 18, 18, -1, 16}));
}

// With its map folder, an Argoverse 2 log labels the ground as the challenge does: points within 0.3 m of the
// raster's height at their city position (pixel = s·(R·xy + t)); off the raster, or on a NaN pixel, not ground.
TEST(SweepLog, Av2MapRasterLabelsTheGround) {
  testing::TempDir dir;
  const fs::path log_dir = fs::path(dir.path()) / "log";
  fs::copy(fs::path(SCENEFLOW_IO_DATA_DIR) / "av2-log", log_dir, fs::copy_options::recursive);
  const SweepLog plain(log_dir.string(), LogFormat::kAv2);
  const core::FramePair before = plain.pair(0);
  EXPECT_EQ(before.labels.count("ground"), 0u);
  const Eigen::Matrix4d pose0 = *plain.sweeps()[0].pose;

  // A 2 m raster (s = 0.5) over the city square [80, 140) x [30, 90): pixel (col, row) = 0.5 * (x - 80, y - 30).
  const double level = pose0(2, 3) + before.pos1(0, 2);  // the height of frame 1's first point
  const int side = 30;
  std::vector<float> heights(side * side, static_cast<float>(level));
  const Eigen::Vector3d nan_at = pose0.topLeftCorner<3, 3>() * before.pos1.row(2).transpose().cast<double>() +
                                 pose0.topRightCorner<3, 1>();
  const auto pixel_of = [&](const Eigen::Vector3d& city) {
    return static_cast<int>(0.5 * (city.y() - 30)) * side + static_cast<int>(0.5 * (city.x() - 80));
  };
  heights[static_cast<std::size_t>(pixel_of(nan_at))] = std::nanf("");
  fs::create_directories(log_dir / "map");
  write_npy((log_dir / "map" / "log_ground_height_surface____PIT.npy").string(),
            NpyArray::from_vector(heights, {side, side}));
  testing::write_text((log_dir / "map" / "log___img_Sim2_city.json").string(),
                      R"({"R": [1.0, 0.0, 0.0, 1.0], "t": [-80.0, -30.0], "s": 0.5})");
  const SweepLog log(log_dir.string(), LogFormat::kAv2);
  const core::FramePair pair = log.pair(0);
  const std::vector<std::int32_t>& ground = pair.labels.at("ground");
  ASSERT_EQ(ground.size(), static_cast<std::size_t>(pair.pos1.rows()));
  for (Eigen::Index i = 0; i < pair.pos1.rows(); ++i) {
    const Eigen::Vector3d city =
        pose0.topLeftCorner<3, 3>() * pair.pos1.row(i).transpose().cast<double>() + pose0.topRightCorner<3, 1>();
    const bool on_raster = city.x() >= 80 && city.x() < 140 && city.y() >= 30 && city.y() < 90;
    const bool expected = on_raster && pixel_of(city) != pixel_of(nan_at) && std::abs(city.z() - level) <= 0.3;
    EXPECT_EQ(ground[static_cast<std::size_t>(i)], expected ? 1 : 0) << "point " << i;
  }
  EXPECT_EQ(ground[0], 1);
  EXPECT_EQ(pair.labels2.at("ground").size(), static_cast<std::size_t>(pair.pos2.rows()));

  testing::write_text((log_dir / "map" / "log___img_Sim2_city.json").string(), R"({"R": [1.0, 0.0], "s": 0.5})");
  EXPECT_FILE_ERROR(SweepLog(log_dir.string(), LogFormat::kAv2), "img_Sim2_city.json", "\"R\" as 4 numbers");
}

TEST(SweepLog, Av2LogWithoutPosesOrAnnotationsSaysSo) {
  testing::TempDir dir;
  const fs::path src = fs::path(SCENEFLOW_IO_DATA_DIR) / "av2-log" / "sensors" / "lidar";
  const fs::path lidar = fs::path(dir.path()) / "sensors" / "lidar";
  fs::create_directories(lidar);
  fs::copy(src, lidar);
  const SweepLog log(dir.path(), LogFormat::kAv2);
  EXPECT_FALSE(log.has_poses());
  const core::FramePair pair = log.pair(0);
  EXPECT_FALSE(pair.ego_motion.has_value());
  EXPECT_FALSE(pair.flow.has_value());
  ASSERT_GE(log.notes().size(), 2u);
  EXPECT_NE(log.notes()[0].find("city_SE3_egovehicle.feather"), std::string::npos);
  testing::write_text((lidar / "later.feather").string(), "x");
  expect_error_mentions<core::FileError>([&] { SweepLog(dir.path(), LogFormat::kAv2); },
                                         {"later.feather", "timestamp"});
  fs::remove(lidar / "later.feather");
  testing::write_text((lidar / "1200000000.feather").string(), "ARROW1 but not really");
  const SweepLog broken(dir.path(), LogFormat::kAv2);
  expect_error_mentions<core::FileError>([&] { broken.sweep(2); }, {"1200000000.feather"});
}

}  // namespace
}  // namespace sceneflow::io
