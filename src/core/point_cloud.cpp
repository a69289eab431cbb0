#include "sceneflow/core/point_cloud.hpp"

namespace sceneflow::core {

Points select_rows(const Points& points, const std::vector<std::int64_t>& indices) {
  Points out(static_cast<Eigen::Index>(indices.size()), 3);
  for (std::size_t i = 0; i < indices.size(); ++i) out.row(i) = points.row(indices[i]);
  return out;
}

namespace {
template <typename T>
std::vector<T> select_values(const std::vector<T>& values, const std::vector<std::int64_t>& indices) {
  std::vector<T> out;
  out.reserve(indices.size());
  for (std::int64_t i : indices) out.push_back(values[static_cast<std::size_t>(i)]);
  return out;
}
}  // namespace

PointCloud select_points(const PointCloud& cloud, const std::vector<std::int64_t>& indices) {
  PointCloud out;
  out.xyz = select_rows(cloud.xyz, indices);
  for (const auto& [name, values] : cloud.fields) out.fields[name] = select_values(values, indices);
  return out;
}

FramePair select_points(const FramePair& pair, const std::vector<std::int64_t>& indices1,
                        const std::vector<std::int64_t>& indices2) {
  FramePair out;
  out.pos1 = select_rows(pair.pos1, indices1);
  out.pos2 = select_rows(pair.pos2, indices2);
  if (pair.flow) out.flow = select_rows(*pair.flow, indices1);
  if (pair.color1) out.color1 = select_rows(*pair.color1, indices1);
  if (pair.color2) out.color2 = select_rows(*pair.color2, indices2);
  for (const auto& [name, values] : pair.labels) out.labels[name] = select_values(values, indices1);
  for (const auto& [name, values] : pair.labels2) out.labels2[name] = select_values(values, indices2);
  for (const auto& [name, points] : pair.estimates) out.estimates[name] = select_rows(points, indices1);
  out.ego_motion = pair.ego_motion;
  out.dt = pair.dt;
  return out;
}

}  // namespace sceneflow::core
