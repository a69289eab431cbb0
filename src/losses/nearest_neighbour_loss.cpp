#include "sceneflow/losses/nearest_neighbour_loss.hpp"

#include <ATen/ATen.h>

#include "sceneflow/ops/point_ops.hpp"
#include "tensor_checks.hpp"

namespace sceneflow::losses {

NearestNeighbours nearest_neighbours(const at::Tensor& moved, const at::Tensor& target) {
  detail::check_points(moved, "moved");
  detail::check_points(target, "target");
  TORCH_CHECK(moved.size(0) == target.size(0), "target: expected batch size ", moved.size(0), " (of moved), got ",
              target.size(0));
  TORCH_CHECK(moved.scalar_type() == target.scalar_type(), "target: expected the dtype of moved (", moved.scalar_type(),
              "), got ", target.scalar_type());
  TORCH_CHECK(target.size(1) > 0 || moved.size(1) == 0, "target: no points to be a nearest neighbour");
  // The correspondence is a hard assignment: no gradient through the search
  // (ICP-style, Section 3 "Nearest Neighbor Loss").
  const at::Tensor query = moved.detach();
  const at::Tensor points = target.detach();
  NearestNeighbours out;
  out.index = std::get<1>(ops::knn(query, points, 1)).squeeze(2);
  out.points = ops::gather_points(points, out.index);
  return out;
}

at::Tensor squared_distance_loss(const at::Tensor& moved, const at::Tensor& neighbours) {
  detail::check_points(moved, "moved");
  detail::check_points(neighbours, "neighbours");
  detail::check_same(moved, "moved", neighbours, "neighbours");
  return detail::mean_squared_norm(moved - neighbours.detach());
}

at::Tensor nearest_neighbour_loss(const at::Tensor& moved, const at::Tensor& target) {
  return squared_distance_loss(moved, nearest_neighbours(moved, target).points);
}

}  // namespace sceneflow::losses
