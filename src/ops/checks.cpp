#include "checks.hpp"

#include <ATen/ATen.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>

namespace sceneflow::ops::detail {

std::string shape_string(const at::Tensor& t) {
  std::ostringstream out;
  out << '[';
  for (std::int64_t d = 0; d < t.dim(); ++d) out << (d ? "," : "") << t.size(d);
  out << ']';
  return out.str();
}

std::string dtype_name(const at::Tensor& t) {
  switch (t.scalar_type()) {
    case at::kFloat:
      return "float32";
    case at::kDouble:
      return "float64";
    case at::kHalf:
      return "float16";
    case at::kBFloat16:
      return "bfloat16";
    case at::kLong:
      return "int64";
    case at::kInt:
      return "int32";
    case at::kShort:
      return "int16";
    case at::kChar:
      return "int8";
    case at::kByte:
      return "uint8";
    case at::kBool:
      return "bool";
    default:
      return c10::toString(t.scalar_type());
  }
}

namespace {

bool is_float_or_double(const at::Tensor& t) { return t.scalar_type() == at::kFloat || t.scalar_type() == at::kDouble; }

void check_defined(const char* op, const char* arg, const at::Tensor& t) {
  TORCH_CHECK(t.defined(), op, ": ", arg, " is an undefined tensor");
}

}  // namespace

void check_coords(const char* op, const char* arg, const at::Tensor& t, const char* shape) {
  check_defined(op, arg, t);
  TORCH_CHECK(t.dim() == 3 && t.size(2) == 3, op, ": ", arg, " must be ", shape, ", got ", shape_string(t));
  TORCH_CHECK(is_float_or_double(t), op, ": ", arg, " must be float32 or float64, got ", dtype_name(t));
}

void check_features(const char* op, const char* arg, const at::Tensor& t, const char* shape) {
  check_defined(op, arg, t);
  TORCH_CHECK(t.dim() == 3, op, ": ", arg, " must be ", shape, ", got ", shape_string(t));
  TORCH_CHECK(is_float_or_double(t), op, ": ", arg, " must be float32 or float64, got ", dtype_name(t));
}

void check_indices(const char* op, const char* arg, const at::Tensor& t, std::int64_t dim, const char* shape) {
  check_defined(op, arg, t);
  TORCH_CHECK(t.dim() == dim, op, ": ", arg, " must be ", shape, ", got ", shape_string(t));
  TORCH_CHECK(t.scalar_type() == at::kLong, op, ": ", arg, " must be int64, got ", dtype_name(t));
}

void check_same_batch(const char* op, const char* arg, const at::Tensor& t, const char* ref_arg,
                      const at::Tensor& ref) {
  TORCH_CHECK(t.size(0) == ref.size(0), op, ": ", arg, " has batch ", t.size(0), " but ", ref_arg, " has batch ",
              ref.size(0));
}

void check_same_dtype(const char* op, const char* arg, const at::Tensor& t, const char* ref_arg,
                      const at::Tensor& ref) {
  TORCH_CHECK(t.scalar_type() == ref.scalar_type(), op, ": ", arg, " has dtype ", dtype_name(t), " but ", ref_arg,
              " has dtype ", dtype_name(ref));
}

void check_same_device(const char* op, const char* arg, const at::Tensor& t, const char* ref_arg,
                       const at::Tensor& ref) {
  TORCH_CHECK(t.device() == ref.device(), op, ": ", arg, " is on ", t.device(), " but ", ref_arg, " is on ",
              ref.device());
}

void check_finite_coords(const char* op, const char* arg, const at::Tensor& t) {
  if (t.numel() == 0) return;
  // Squared distances of three coordinates of magnitude a reach 12 a^2; keep them finite with a wide margin.
  const double limit = t.scalar_type() == at::kFloat ? 1e18 : 1e150;
  double largest = 0;
  if (t.device().is_cpu()) {
    // A plain serial loop: cheaper than two ATen ops (and their parallel regions) for the sizes used here.
    const auto c = t.contiguous();
    AT_DISPATCH_FLOATING_TYPES(c.scalar_type(), "check_finite_coords", [&] {
      const auto* p = c.data_ptr<scalar_t>();
      scalar_t worst = 0;
      for (std::int64_t i = 0; i < c.numel(); ++i) {
        const scalar_t a = std::abs(p[i]);
        if (std::isnan(a)) {
          worst = a;
          break;
        }
        worst = a > worst ? a : worst;
      }
      largest = static_cast<double>(worst);
    });
  } else {
    largest = t.abs().max().item<double>();  // NaN propagates through max
  }
  TORCH_CHECK(largest <= limit, op, ": ", arg, " must hold finite coordinates with magnitude <= ", limit,
              ", got a value of ", largest);
}

void check_index_range(const char* op, const char* arg, const at::Tensor& idx, std::int64_t n, const char* target_arg) {
  if (idx.numel() == 0) return;
  std::int64_t low = 0;
  std::int64_t high = 0;
  if (idx.device().is_cpu()) {
    const auto c = idx.contiguous();
    const auto* p = c.data_ptr<std::int64_t>();
    low = high = p[0];
    for (std::int64_t i = 1; i < c.numel(); ++i) {
      low = p[i] < low ? p[i] : low;
      high = p[i] > high ? p[i] : high;
    }
  } else {
    const auto [lo, hi] = at::aminmax(idx);
    low = lo.item<std::int64_t>();
    high = hi.item<std::int64_t>();
  }
  TORCH_CHECK(low >= 0 && high < n, op, ": ", arg, " holds index ", (low < 0 ? low : high), " out of range [0,", n,
              ") for ", target_arg, " with ", n, " points");
}

}  // namespace sceneflow::ops::detail
