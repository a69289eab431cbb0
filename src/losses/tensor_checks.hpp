#pragma once
// Shape contracts shared by the loss functions.

#include <ATen/ATen.h>

#include <string>

namespace sceneflow::losses::detail {

/// `t` is a defined [B,N,3] float32/float64 tensor; messages name `name`.
inline void check_points(const at::Tensor& t, const char* name) {
  TORCH_CHECK(t.defined(), name, ": expected a [B,N,3] tensor, got an undefined tensor");
  TORCH_CHECK(t.dim() == 3 && t.size(2) == 3, name, ": expected shape [B,N,3], got ", t.sizes());
  TORCH_CHECK(t.scalar_type() == at::kFloat || t.scalar_type() == at::kDouble, name,
              ": expected float32 or float64, got ", t.scalar_type());
}

/// `b` has the same shape, dtype and device as `a`.
inline void check_same(const at::Tensor& a, const char* name_a, const at::Tensor& b, const char* name_b) {
  TORCH_CHECK(a.sizes() == b.sizes(), name_b, ": expected the shape of ", name_a, " ", a.sizes(), ", got ", b.sizes());
  TORCH_CHECK(a.scalar_type() == b.scalar_type(), name_b, ": expected the dtype of ", name_a, " (", a.scalar_type(),
              "), got ", b.scalar_type());
  TORCH_CHECK(a.device() == b.device(), name_b, ": expected the device of ", name_a, " (", a.device(), "), got ",
              b.device());
}

/// Mean over points of the squared row norms of `diff` [B,N,3]; 0 for no points.
inline at::Tensor mean_squared_norm(const at::Tensor& diff) {
  if (diff.numel() == 0) return at::zeros({}, diff.options());
  return diff.pow(2).sum(2).mean();
}

}  // namespace sceneflow::losses::detail
