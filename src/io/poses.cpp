#include "sceneflow/io/poses.hpp"

#include <Eigen/LU>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>

#include "sceneflow/core/error.hpp"
#include "sceneflow/io/atomic_file.hpp"

namespace sceneflow::io {

std::vector<Eigen::Matrix4d> read_poses(const std::string& path) {
  const std::vector<std::uint8_t> bytes = read_file_bytes(path);
  std::istringstream text(std::string(bytes.begin(), bytes.end()));
  std::vector<Eigen::Matrix4d> poses;
  std::string line;
  std::int64_t number = 0;
  while (std::getline(text, line)) {
    ++number;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    std::istringstream fields(line);
    std::vector<double> v;
    std::string token;
    while (fields >> token) {
      char* end = nullptr;
      const double x = std::strtod(token.c_str(), &end);
      if (end == token.c_str() || *end != '\0' || !std::isfinite(x)) {
        throw core::FileError(path, "line " + std::to_string(number) + ": '" + token + "' is not a finite number");
      }
      v.push_back(x);
    }
    if (v.size() != 12) {
      throw core::FileError(path, "line " + std::to_string(number) + ": expected 12 numbers (a 3x4 pose), got " + std::to_string(v.size()));
    }
    Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) m(r, c) = v[static_cast<std::size_t>(r * 4 + c)];
    const Eigen::Matrix3d rot = m.topLeftCorner<3, 3>();
    if ((rot.transpose() * rot - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-3 || rot.determinant() <= 0) {
      throw core::FileError(path, "line " + std::to_string(number) + ": the 3x3 block is not a rotation");
    }
    poses.push_back(m);
  }
  return poses;
}

void write_poses(const std::string& path, const std::vector<Eigen::Matrix4d>& poses) {
  std::string text;
  for (const Eigen::Matrix4d& m : poses) {
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) {
        char number[32];
        std::snprintf(number, sizeof number, "%s%.17g", r == 0 && c == 0 ? "" : " ", m(r, c));
        text += number;
      }
    text += "\n";
  }
  write_file_atomically(path, std::vector<std::uint8_t>(text.begin(), text.end()));
}

Eigen::Matrix4d relative_motion(const Eigen::Matrix4d& pose_i, const Eigen::Matrix4d& pose_j) {
  Eigen::Matrix4d inverse_j = Eigen::Matrix4d::Identity();
  const Eigen::Matrix3d rt = pose_j.topLeftCorner<3, 3>().transpose();
  inverse_j.topLeftCorner<3, 3>() = rt;
  inverse_j.topRightCorner<3, 1>() = -rt * pose_j.topRightCorner<3, 1>();
  return inverse_j * pose_i;
}

}  // namespace sceneflow::io
