#pragma once

// Input contract checks shared by the op files. Every failure is a c10::Error (TORCH_CHECK) whose message starts
// with "<op>: <argument>" and states what was expected and what was given.

#include <ATen/core/Tensor.h>

#include <cstdint>
#include <string>

namespace sceneflow::ops::detail {

/// "[4,10]" (no spaces, so messages read like the documented shapes).
std::string shape_string(const at::Tensor& t);

/// t must be [B,X,3] float32/float64; `shape` is the documented form, e.g. "[B,M,3]".
void check_coords(const char* op, const char* arg, const at::Tensor& t, const char* shape);

/// t must be [B,X,C] float32/float64.
void check_features(const char* op, const char* arg, const at::Tensor& t, const char* shape);

/// t must have `dim` dimensions and dtype int64.
void check_indices(const char* op, const char* arg, const at::Tensor& t, std::int64_t dim, const char* shape);

/// Same batch size (dim 0), dtype and device as the reference argument.
void check_same_batch(const char* op, const char* arg, const at::Tensor& t, const char* ref_arg, const at::Tensor& ref);
void check_same_dtype(const char* op, const char* arg, const at::Tensor& t, const char* ref_arg, const at::Tensor& ref);
void check_same_device(const char* op, const char* arg, const at::Tensor& t, const char* ref_arg,
                       const at::Tensor& ref);

/// Coordinates must be finite and small enough that squared distances stay finite (NaN would make neighbour
/// search meaningless and can break the kd-tree).
void check_finite_coords(const char* op, const char* arg, const at::Tensor& t);

/// Every index must lie in [0, n); n is the size of dimension 1 of `target_arg`.
void check_index_range(const char* op, const char* arg, const at::Tensor& idx, std::int64_t n, const char* target_arg);

/// Readable dtype name ("float32", "int64", ...).
std::string dtype_name(const at::Tensor& t);

}  // namespace sceneflow::ops::detail
