#include "sceneflow/losses/cycle_consistency_loss.hpp"

#include <ATen/ATen.h>

#include <cmath>

#include "tensor_checks.hpp"

namespace sceneflow::losses {

at::Tensor anchor_points(const at::Tensor& moved, const at::Tensor& neighbours, double lambda) {
  detail::check_points(moved, "moved");
  detail::check_points(neighbours, "neighbours");
  detail::check_same(moved, "moved", neighbours, "neighbours");
  TORCH_CHECK(std::isfinite(lambda) && lambda >= 0.0 && lambda <= 1.0, "lambda: expected a value in [0,1], got ",
              lambda);
  if (lambda == 1.0) return moved;
  return moved * lambda + neighbours.detach() * (1.0 - lambda);
}

at::Tensor cycle_consistency_loss(const at::Tensor& start, const at::Tensor& reverse_flow, const at::Tensor& origin) {
  detail::check_points(start, "start");
  detail::check_points(reverse_flow, "reverse_flow");
  detail::check_points(origin, "origin");
  detail::check_same(start, "start", reverse_flow, "reverse_flow");
  detail::check_same(start, "start", origin, "origin");
  return detail::mean_squared_norm(start + reverse_flow - origin);
}

}  // namespace sceneflow::losses
