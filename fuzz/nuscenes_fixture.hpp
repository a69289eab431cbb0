#pragma once
// The tiny nuScenes dataroot of the nuscenes_log fuzzer (and its seed corpus): the NuscenesLog fixture of
// tests/io/sweep_log_test.cpp. Two scenes; scene-0001 has LIDAR_TOP sweeps k0, s1, k2 and one listed sweep that is
// not on disk, plus a camera record; scene-0002 has other, other2.

#include <array>
#include <string_view>

namespace sceneflow::fuzz {

struct NuscenesTable {
  std::string_view name;  // file in v1.0-mini/
  std::string_view json;
};

inline constexpr std::array<NuscenesTable, 6> kNuscenesTables{{
    {"scene.json", R"([{"token":"sc1","name":"scene-0001","first_sample_token":"a"},
 {"token":"sc2","name":"scene-0002","first_sample_token":"c"}])"},
    {"sample.json", R"([{"token":"a","scene_token":"sc1"},{"token":"b","scene_token":"sc1"},
 {"token":"c","scene_token":"sc2"}])"},
    {"sensor.json", R"([{"token":"lid","channel":"LIDAR_TOP","modality":"lidar"},
 {"token":"cam","channel":"CAM_FRONT","modality":"camera"}])"},
    {"calibrated_sensor.json", R"([{"token":"cl","sensor_token":"lid","translation":[0.9,0,1.8],
 "rotation":[0.7071067811865476,0,0,0.7071067811865476]},
 {"token":"cc","sensor_token":"cam","translation":[1,0,1.5],"rotation":[1,0,0,0]}])"},
    {"ego_pose.json", R"([{"token":"e0","timestamp":1000000,"translation":[100,200,0],"rotation":[1,0,0,0]},
 {"token":"e1","timestamp":1050000,"translation":[101,200,0],"rotation":[1,0,0,0]},
 {"token":"e2","timestamp":1100000,"translation":[102,200.1,0],"rotation":[0.998750,0,0,0.049979]},
 {"token":"e3","timestamp":1150000,"translation":[103,200,0],"rotation":[1,0,0,0]},
 {"token":"e9","timestamp":1000000,"translation":[0,0,0],"rotation":[1,0,0,0]}])"},
    {"sample_data.json", R"([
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
  "filename":"samples/LIDAR_TOP/other2.pcd.bin","is_key_frame":true}])"},
}};

/// The sweeps on disk, relative to the dataroot.
inline constexpr std::array<std::string_view, 5> kNuscenesSweeps{
    "samples/LIDAR_TOP/k0.pcd.bin", "sweeps/LIDAR_TOP/s1.pcd.bin", "samples/LIDAR_TOP/k2.pcd.bin",
    "samples/LIDAR_TOP/other.pcd.bin", "samples/LIDAR_TOP/other2.pcd.bin"};

}  // namespace sceneflow::fuzz
