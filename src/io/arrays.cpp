#include "sceneflow/io/arrays.hpp"

#include <cstring>
#include <limits>

#include "sceneflow/core/error.hpp"

namespace sceneflow::io {

std::string shape_text(const std::vector<std::int64_t>& shape) {
  std::string text = "[";
  for (std::size_t i = 0; i < shape.size(); ++i) {
    if (i > 0) text += ",";
    text += std::to_string(shape[i]);
  }
  return text + "]";
}

namespace {
template <typename From>
void copy_converted(const std::uint8_t* bytes, std::size_t n, float* out) {
  const From* in = reinterpret_cast<const From*>(bytes);
  for (std::size_t i = 0; i < n; ++i) out[i] = static_cast<float>(in[i]);
}
}  // namespace

core::Points points_from_array(const NpyArray& a, const std::string& path, const std::string& name) {
  if (a.shape.size() != 2 || a.shape[1] != 3) {
    throw core::FileError(path, "array '" + name + "' has shape " + shape_text(a.shape) + ", expected [N,3]");
  }
  if (a.dtype == DType::kBool) {
    throw core::FileError(path, "array '" + name + "' has dtype bool, expected a numeric dtype");
  }
  const std::size_t n = static_cast<std::size_t>(a.shape[0]) * 3;
  if (a.bytes.size() != n * dtype_size(a.dtype)) {
    throw core::FileError(path, "array '" + name + "' holds " + std::to_string(a.bytes.size()) +
                                    " bytes, inconsistent with its shape");
  }
  core::Points points(static_cast<Eigen::Index>(a.shape[0]), 3);
  float* out = points.data();  // row-major [N,3]: the same layout as the C-order array
  switch (a.dtype) {
    case DType::kFloat32:
      if (n > 0) std::memcpy(out, a.bytes.data(), n * sizeof(float));
      break;
    case DType::kFloat64: copy_converted<double>(a.bytes.data(), n, out); break;
    case DType::kInt32: copy_converted<std::int32_t>(a.bytes.data(), n, out); break;
    case DType::kInt64: copy_converted<std::int64_t>(a.bytes.data(), n, out); break;
    case DType::kUInt8: copy_converted<std::uint8_t>(a.bytes.data(), n, out); break;
    case DType::kBool: break;
  }
  return points;
}

NpyArray array_from_points(const core::Points& p) {
  NpyArray a;
  a.dtype = DType::kFloat32;
  a.shape = {static_cast<std::int64_t>(p.rows()), 3};
  a.bytes.resize(static_cast<std::size_t>(p.rows()) * 3 * sizeof(float));
  if (!a.bytes.empty()) std::memcpy(a.bytes.data(), p.data(), a.bytes.size());
  return a;
}

bool is_label_array(const NpyArray& a) { return a.shape.size() == 1 && !is_floating(a.dtype); }

std::vector<std::int32_t> labels_from_array(const NpyArray& a, const std::string& path, const std::string& name) {
  if (a.shape.size() != 1) {
    throw core::FileError(path, "array '" + name + "' has shape " + shape_text(a.shape) + ", expected [N]");
  }
  if (is_floating(a.dtype)) {
    throw core::FileError(path, "array '" + name + "' has dtype " + dtype_name(a.dtype) +
                                    ", expected an integer or bool dtype");
  }
  const std::size_t n = static_cast<std::size_t>(a.shape[0]);
  if (a.bytes.size() != n * dtype_size(a.dtype)) {
    throw core::FileError(path, "array '" + name + "' holds " + std::to_string(a.bytes.size()) +
                                    " bytes, inconsistent with its shape");
  }
  std::vector<std::int32_t> labels(n);
  if (a.dtype == DType::kInt32) {
    if (n > 0) std::memcpy(labels.data(), a.bytes.data(), n * sizeof(std::int32_t));
  } else if (a.dtype == DType::kInt64) {
    const auto* in = reinterpret_cast<const std::int64_t*>(a.bytes.data());
    for (std::size_t i = 0; i < n; ++i) {
      if (in[i] < std::numeric_limits<std::int32_t>::min() || in[i] > std::numeric_limits<std::int32_t>::max()) {
        throw core::FileError(path, "array '" + name + "' has value " + std::to_string(in[i]) + " at index " +
                                        std::to_string(i) + ", outside the int32 range");
      }
      labels[i] = static_cast<std::int32_t>(in[i]);
    }
  } else if (a.dtype == DType::kBool) {
    for (std::size_t i = 0; i < n; ++i) labels[i] = a.bytes[i] != 0 ? 1 : 0;
  } else {
    for (std::size_t i = 0; i < n; ++i) labels[i] = a.bytes[i];
  }
  return labels;
}

NpyArray array_from_labels(const std::vector<std::int32_t>& labels) {
  return NpyArray::from_vector(labels, {static_cast<std::int64_t>(labels.size())});
}

}  // namespace sceneflow::io
