#include "neighbour_max_pool.hpp"

#include <ATen/ATen.h>
#include <ATen/Dispatch.h>
#include <ATen/Parallel.h>
#include <torch/csrc/autograd/custom_function.h>

#include <algorithm>

namespace sceneflow::nn::detail {
namespace {

// One neighbour row folded into the running maximum; non-aliasing pointers and unconditional loads let GCC
// turn the selects into vector blends. Inputs are finite (the model checks its inputs), so NaN handling is
// not needed.
template <typename T>
void fold_row(const T* __restrict__ row, T* __restrict__ best, std::int32_t* __restrict__ arg, std::int32_t j,
              std::int64_t c) {
  for (std::int64_t ch = 0; ch < c; ++ch) {
    const T v = row[ch];
    const T cur = best[ch];
    const std::int32_t take = v > cur;  // strict: the first maximum wins, as at::max
    best[ch] = std::max(cur, v);
    arg[ch] += take * (j - arg[ch]);
  }
}

template <typename T>
void fold_row(const T* __restrict__ row, T* __restrict__ best, std::int64_t c) {
  for (std::int64_t ch = 0; ch < c; ++ch) best[ch] = std::max(best[ch], row[ch]);
}

template <typename T>
void max_pool_kernel(const T* x, T* out, std::int32_t* arg, std::int64_t groups, std::int64_t k,
                     std::int64_t c) {
  const std::int64_t grain = std::max<std::int64_t>(1, 16384 / std::max<std::int64_t>(1, k * c));
  at::parallel_for(0, groups, grain, [&](std::int64_t begin, std::int64_t end) {
    for (std::int64_t g = begin; g < end; ++g) {
      const T* src = x + g * k * c;
      T* dst = out + g * c;
      std::copy(src, src + c, dst);
      if (arg != nullptr) {
        std::int32_t* a = arg + g * c;
        std::fill(a, a + c, 0);
        for (std::int64_t j = 1; j < k; ++j) fold_row(src + j * c, dst, a, static_cast<std::int32_t>(j), c);
      } else {
        for (std::int64_t j = 1; j < k; ++j) fold_row(src + j * c, dst, c);
      }
    }
  });
}

template <typename T>
void max_pool_backward_kernel(const T* grad, const std::int32_t* arg, T* grad_x, std::int64_t groups,
                              std::int64_t k, std::int64_t c) {
  const std::int64_t grain = std::max<std::int64_t>(1, 16384 / std::max<std::int64_t>(1, k * c));
  at::parallel_for(0, groups, grain, [&](std::int64_t begin, std::int64_t end) {
    for (std::int64_t g = begin; g < end; ++g) {
      T* dst = grad_x + g * k * c;
      std::fill(dst, dst + k * c, T(0));
      for (std::int64_t ch = 0; ch < c; ++ch) dst[arg[g * c + ch] * c + ch] = grad[g * c + ch];
    }
  });
}

at::Tensor pool(const at::Tensor& x, at::Tensor* arg) {
  const std::int64_t groups = x.size(0), k = x.size(1), c = x.size(2);
  at::Tensor out = at::empty({groups, c}, x.options());
  if (arg != nullptr) *arg = at::empty({groups, c}, x.options().dtype(at::kInt));
  AT_DISPATCH_FLOATING_TYPES(x.scalar_type(), "neighbour_max_pool", [&] {
    max_pool_kernel<scalar_t>(x.data_ptr<scalar_t>(), out.data_ptr<scalar_t>(),
                              arg != nullptr ? arg->data_ptr<std::int32_t>() : nullptr, groups, k, c);
  });
  return out;
}

class NeighbourMaxPool : public torch::autograd::Function<NeighbourMaxPool> {
 public:
  static at::Tensor forward(torch::autograd::AutogradContext* ctx, const at::Tensor& x) {
    at::Tensor arg;
    at::Tensor out = pool(x, &arg);
    ctx->save_for_backward({arg});
    ctx->saved_data["k"] = x.size(1);
    return out;
  }

  static torch::autograd::variable_list backward(torch::autograd::AutogradContext* ctx,
                                                 torch::autograd::variable_list grads) {
    const at::Tensor arg = ctx->get_saved_variables()[0];
    const at::Tensor grad = grads[0].contiguous();
    const std::int64_t groups = arg.size(0), c = arg.size(1), k = ctx->saved_data["k"].toInt();
    at::Tensor grad_x = at::empty({groups, k, c}, grad.options());
    AT_DISPATCH_FLOATING_TYPES(grad.scalar_type(), "neighbour_max_pool_backward", [&] {
      max_pool_backward_kernel<scalar_t>(grad.data_ptr<scalar_t>(), arg.data_ptr<std::int32_t>(),
                                         grad_x.data_ptr<scalar_t>(), groups, k, c);
    });
    return {grad_x};
  }
};

}  // namespace

at::Tensor neighbour_max_pool(const at::Tensor& x) {
  TORCH_CHECK(x.dim() == 3 && x.size(1) >= 1, "neighbour_max_pool: x must be [G,K>=1,C], got ", x.sizes());
  const at::Tensor input = x.contiguous();
  if (!(at::GradMode::is_enabled() && input.requires_grad())) return pool(input, nullptr);
  return NeighbourMaxPool::apply(input);
}

}  // namespace sceneflow::nn::detail
