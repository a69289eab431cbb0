// Writes the fuzzers' seed corpus: a few tiny valid files per format family,
// into <root>/<format>/ (default root: fuzz/corpus), and valid inputs of the
// driving-log targets into <root>/{kitti,nuscenes,av2}_log/ (av2_log from the
// fixture log, argv[2], default tests/io/data/av2-log). Fixed values, so a
// rerun reproduces the same files.

#include <cstdio>
#include <filesystem>
#include <string>

#include "log_fuzz_support.hpp"
#include "nuscenes_fixture.hpp"

#include "sceneflow/io/atomic_file.hpp"
#include "sceneflow/io/flyingthings_npz.hpp"
#include "sceneflow/io/npy.hpp"
#include "sceneflow/io/npz.hpp"
#include "sceneflow/io/pcd.hpp"
#include "sceneflow/io/ply.hpp"
#include "sceneflow/io/raw_sweeps.hpp"
#include "sceneflow/io/scene_flow_npz.hpp"

namespace {

namespace io = sceneflow::io;
namespace core = sceneflow::core;

core::Points points(int n, float offset) {
  core::Points p(n, 3);
  for (int i = 0; i < n; ++i) p.row(i) << offset + i, offset - 0.5f * i, 0.25f * i;
  return p;
}

core::PointCloud cloud(int n) {
  core::PointCloud c;
  c.xyz = points(n, 1.0f);
  for (int i = 0; i < n; ++i) {
    c.fields["intensity"].push_back(0.125f * i);
    c.fields["red"].push_back(static_cast<float>(40 * i));
    c.fields["green"].push_back(200.0f);
    c.fields["blue"].push_back(static_cast<float>(i));
  }
  return c;
}

void put(const std::string& path, const std::vector<std::uint8_t>& bytes) { io::write_file_atomically(path, bytes); }

void put_text(const std::string& path, const std::string& text) { put(path, {text.begin(), text.end()}); }

/// A .npy file with a hand-written header (format `major`.0), padded to 64 bytes.
std::string npy_text(std::string header, const std::string& data, int major) {
  const std::size_t prefix = major == 1 ? 10 : 12;
  while ((prefix + header.size() + 1) % 64 != 0) header += ' ';
  header += '\n';
  std::string out = std::string("\x93NUMPY", 6) + static_cast<char>(major) + '\0';
  for (std::size_t i = 0; i < prefix - 8; ++i) out += static_cast<char>((header.size() >> (8 * i)) & 0xff);
  return out + header + data;
}

/// A log fuzzer input: the mode byte, then the parts joined by the separator.
std::string log_input(char mode, const std::vector<std::string>& parts) {
  std::string out(1, mode);
  for (std::size_t i = 0; i < parts.size(); ++i) out += (i ? std::string(sceneflow::fuzz::kPartSeparator) : "") + parts[i];
  return out;
}

// The driving-log fuzzers' seeds (see kitti_log_fuzzer.cpp, nuscenes_log_fuzzer.cpp, av2_log_fuzzer.cpp for the
// modes); av2_log's are the files of the fixture log `av2_fixture` with their mode byte.
void put_log_seeds(const std::string& root, const std::string& av2_fixture) {
  for (const char* target : {"kitti_log", "nuscenes_log", "av2_log"}) std::filesystem::create_directories(root + "/" + target);
  const std::string poses3 =
      "1 0 0 0 0 1 0 0 0 0 1 0\n"
      "0.9987502 0 0.0499792 0.1 0 1 0 0 -0.0499792 0 0.9987502 1.2\n"
      "0.9950042 0 0.0998334 0.2 0 1 0 0 -0.0998334 0 0.9950042 2.5\n";
  const std::string calib = "P0: 1 0 0 0 0 1 0 0 0 0 1 0\nTr: 0 -1 0 -0.004 0 0 -1 -0.076 1 0 0 -0.27\n";
  const std::string times3 = "0.000000e+00\n1.036000e-01\n2.073000e-01\n";
  put_text(root + "/kitti_log/odometry_3.bin", log_input(4, {poses3, calib, times3}));
  put_text(root + "/kitti_log/odometry_devkit_poses_2.bin",
           log_input(16, {"1 0 0 0 0 1 0 0 0 0 1 0\n1 0 0 0 0 1 0 0 0 0 1 1.5\n"}));
  const std::string stamps = "2011-09-26 13:02:25.964389445\n2011-09-26 13:02:26.067888927\n";
  const std::string imu = "calib_time: 25-May-2012 16:47:16\nR: 1 0 0 0 1 0 0 0 1\nT: -0.81 0.32 -0.8\n";
  const std::string rest = " 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 4 10 4 4 0\n";
  put_text(root + "/kitti_log/raw_2.bin",
           log_input(1, {stamps, imu, "49.0 8.4 112.0 0 0 1.5707963" + rest, "49.0 8.40001 112.05 0 0 1.5707963" + rest}));
  put_text(root + "/kitti_log/raw_3_calib_up.bin",
           log_input(1 | 4 | 16, {stamps + "2011-09-26 13:02:26.171388409\n", imu, "49.0 8.4 112.0 0 0 0" + rest,
                                  "49.0 8.40001 112.0 0 0 0.01" + rest, "49.00001 8.40002 112.1 0.001 0 0.02" + rest}));
  put_text(root + "/kitti_log/sweeps_3.bin", log_input(2 | 4, {poses3, "10.0\n10.05\n10.1\n"}));

  for (std::size_t i = 0; i < sceneflow::fuzz::kNuscenesTables.size(); ++i) {
    const auto& table = sceneflow::fuzz::kNuscenesTables[i];
    put_text(root + "/nuscenes_log/" + std::string(table.name),
             std::string(1, static_cast<char>(i)) + std::string(table.json));
  }
  core::PointCloud sweep;
  sweep.xyz = points(3, 2.0f);
  sweep.fields["intensity"] = {1, 2, 3};
  sweep.fields["ring"] = {0, 1, 2};
  const std::string tmp = root + "/nuscenes_log/.sweep";
  io::write_nuscenes_bin(tmp, sweep);
  const std::vector<std::uint8_t> sweep_bytes = io::read_file_bytes(tmp);
  std::filesystem::remove(tmp);
  put_text(root + "/nuscenes_log/k0.pcd.bin", "\x06" + std::string(sweep_bytes.begin(), sweep_bytes.end()));
  put_text(root + "/nuscenes_log/s1_scene_from_tables.pcd.bin",
           "\x1f" + std::string(sweep_bytes.begin(), sweep_bytes.end()));

  const char* av2_files[] = {"city_SE3_egovehicle.feather", "annotations.feather", "sensors/lidar/1000000000.feather",
                             "sensors/lidar/1100000000.feather"};
  for (char mode = 0; mode < 5; ++mode) {
    const std::vector<std::uint8_t> bytes = io::read_file_bytes(av2_fixture + "/" + av2_files[mode == 4 ? 3 : mode]);
    put_text(root + "/av2_log/" + std::to_string(static_cast<int>(mode)) + "_" +
                 std::filesystem::path(av2_files[mode == 4 ? 3 : mode]).filename().string(),
             std::string(1, mode) + std::string(bytes.begin(), bytes.end()));
  }
}

}  // namespace

int main(int argc, char** argv) {
  const std::string root = argc > 1 ? argv[1] : "fuzz/corpus";
  const std::string av2_fixture = argc > 2 ? argv[2] : "tests/io/data/av2-log";
  for (const char* format : {"npy", "npz", "ply", "pcd", "bin"}) std::filesystem::create_directories(root + "/" + format);

  put(root + "/npy/f4_4x3.npy", io::serialize_npy(io::NpyArray::from_vector<float>(
                                    {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12}, {4, 3})));
  put(root + "/npy/bool_3.npy", io::serialize_npy(io::NpyArray::from_vector<bool>({true, false, true}, {3})));
  put(root + "/npy/i8_scalar.npy", io::serialize_npy(io::NpyArray::from_vector<std::int64_t>({42}, {})));
  put_text(root + "/npy/fortran_i4_2x2.npy",
           npy_text("{'descr': '<i4', 'fortran_order': True, 'shape': (2, 2), }",
                    std::string("\x01\x00\x00\x00\x03\x00\x00\x00\x02\x00\x00\x00\x04\x00\x00\x00", 16), 1));
  put_text(root + "/npy/v2_u1_2.npy",
           npy_text("{'descr': '|u1', 'fortran_order': False, 'shape': (2,), }", std::string("\x07\x08", 2), 2));

  core::FramePair pair;
  pair.pos1 = points(4, 0.0f);
  pair.pos2 = points(5, 0.5f);
  pair.flow = points(4, 0.1f);
  pair.labels["ground"] = {0, 1, 0, 1};
  pair.labels2["ground"] = {1, 1, 0, 0, 1};
  put(root + "/npz/kitti_deflated.npz", io::serialize_npz(io::kitti_sceneflow_to_npz(pair, "seed"), true));
  put(root + "/npz/kitti_stored.npz", io::serialize_npz(io::kitti_sceneflow_to_npz(pair, "seed"), false));
  pair.pos2 = points(4, 0.5f);
  pair.labels2.clear();
  pair.color1 = points(4, 0.0f);
  pair.color2 = points(4, 0.0f);
  pair.labels = {{"valid", {1, 1, 0, 1}}};
  put(root + "/npz/flyingthings_stored.npz", io::serialize_npz(io::flyingthings_to_npz(pair, "seed"), false));

  put(root + "/ply/binary.ply", io::serialize_ply(cloud(3), io::PlyFormat::kBinaryLittleEndian));
  put(root + "/ply/ascii.ply", io::serialize_ply(cloud(3), io::PlyFormat::kAscii));
  put_text(root + "/ply/ascii_face.ply",
           "ply\nformat ascii 1.0\ncomment seed\nelement vertex 3\nproperty double x\nproperty double y\n"
           "property double z\nproperty uchar red\nproperty short s\nelement face 1\n"
           "property list uchar int vertex_indices\nend_header\n0 0 0 255 -1\n1 0 0 0 2\n0 1 0 7 3\n3 0 1 2\n");

  put(root + "/pcd/binary.pcd", io::serialize_pcd(cloud(3), io::PcdFormat::kBinary));
  put(root + "/pcd/ascii.pcd", io::serialize_pcd(cloud(3), io::PcdFormat::kAscii));
  put_text(root + "/pcd/ascii_types.pcd",
           "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z normal label _\nSIZE 8 4 4 4 2 1\nTYPE F F F F U I\n"
           "COUNT 1 1 1 3 1 1\nWIDTH 2\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2\nDATA ascii\n"
           "1 2 3 0 0 1 7 0\n4 5 6 1 0 0 9 0\n");

  core::PointCloud sweep = cloud(4);
  sweep.fields["ring"] = {0, 1, 2, 3};
  std::vector<std::uint8_t> bytes;
  put(root + "/bin/kitti.bin", [&] {
    const std::string tmp = root + "/bin/.kitti";
    io::write_kitti_bin(tmp, sweep);
    bytes = io::read_file_bytes(tmp);
    std::filesystem::remove(tmp);
    return bytes;
  }());
  put(root + "/bin/nuscenes.pcd.bin", [&] {
    const std::string tmp = root + "/bin/.nuscenes";
    io::write_nuscenes_bin(tmp, sweep);
    bytes = io::read_file_bytes(tmp);
    std::filesystem::remove(tmp);
    return bytes;
  }());
  // fuzz/corpus/feather/ is not written here (the library writes no Arrow files): it holds copies of the
  // Arrow JS fixtures in tests/io/data/ and two LZ4/ZSTD files from the builder in tests/io/feather_test.cpp.
  put_log_seeds(root, av2_fixture);
  std::printf("seed corpus written under %s\n", root.c_str());
  return 0;
}
