#include "gather_add.hpp"

#include <ATen/ATen.h>
#include <ATen/Dispatch.h>
#include <ATen/Parallel.h>
#include <torch/csrc/autograd/custom_function.h>

#include <algorithm>

namespace sceneflow::nn::detail {
namespace {

template <typename T>
void gather_add_kernel(const T* p, const T* q, const std::int64_t* idx, T* out, std::int64_t batch,
                       std::int64_t n, std::int64_t m, std::int64_t k, std::int64_t c, bool relu) {
  const std::int64_t grain = std::max<std::int64_t>(1, 16384 / std::max<std::int64_t>(1, k * c));
  at::parallel_for(0, batch * m, grain, [&](std::int64_t begin, std::int64_t end) {
    for (std::int64_t bm = begin; bm < end; ++bm) {
      const std::int64_t b = bm / m;
      const T* centre = q + bm * c;
      for (std::int64_t j = 0; j < k; ++j) {
        const T* src = p + (b * n + idx[bm * k + j]) * c;
        T* dst = out + (bm * k + j) * c;
        if (relu) {
          for (std::int64_t ch = 0; ch < c; ++ch) dst[ch] = std::max(src[ch] + centre[ch], T(0));
        } else {
          for (std::int64_t ch = 0; ch < c; ++ch) dst[ch] = src[ch] + centre[ch];
        }
      }
    }
  });
}

// grad_p[b, idx[b,m,k], :] += grad[b,m,k,:]; parallel over (batch, channel block) so no two tasks write the
// same element.
template <typename T>
void scatter_add_kernel(const T* grad, const std::int64_t* idx, T* grad_p, std::int64_t batch, std::int64_t n,
                        std::int64_t m, std::int64_t k, std::int64_t c) {
  constexpr std::int64_t kBlock = 32;
  const std::int64_t blocks = (c + kBlock - 1) / kBlock;
  at::parallel_for(0, batch * blocks, 1, [&](std::int64_t begin, std::int64_t end) {
    for (std::int64_t task = begin; task < end; ++task) {
      const std::int64_t b = task / blocks;
      const std::int64_t c0 = (task % blocks) * kBlock, c1 = std::min(c, c0 + kBlock);
      for (std::int64_t r = b * m * k; r < (b + 1) * m * k; ++r) {
        const T* src = grad + r * c;
        T* dst = grad_p + (b * n + idx[r]) * c;
        for (std::int64_t ch = c0; ch < c1; ++ch) dst[ch] += src[ch];
      }
    }
  });
}

at::Tensor gather_add_forward(const at::Tensor& p, const at::Tensor& q, const at::Tensor& idx, bool relu) {
  const std::int64_t batch = idx.size(0), m = idx.size(1), k = idx.size(2), n = p.size(1), c = p.size(2);
  at::Tensor out = at::empty({batch, m, k, c}, p.options());
  AT_DISPATCH_FLOATING_TYPES(p.scalar_type(), "gather_add", [&] {
    gather_add_kernel<scalar_t>(p.data_ptr<scalar_t>(), q.data_ptr<scalar_t>(), idx.data_ptr<std::int64_t>(),
                                out.data_ptr<scalar_t>(), batch, n, m, k, c, relu);
  });
  return out;
}

class GatherAdd : public torch::autograd::Function<GatherAdd> {
 public:
  static at::Tensor forward(torch::autograd::AutogradContext* ctx, const at::Tensor& p, const at::Tensor& q,
                            const at::Tensor& idx) {
    ctx->save_for_backward({idx});
    ctx->saved_data["n"] = p.size(1);
    return gather_add_forward(p, q, idx, false);
  }

  static torch::autograd::variable_list backward(torch::autograd::AutogradContext* ctx,
                                                 torch::autograd::variable_list grads) {
    const at::Tensor idx = ctx->get_saved_variables()[0];
    const at::Tensor grad = grads[0].contiguous();
    const std::int64_t batch = idx.size(0), m = idx.size(1), k = idx.size(2), c = grad.size(3);
    const std::int64_t n = ctx->saved_data["n"].toInt();
    at::Tensor grad_p, grad_q;
    if (ctx->needs_input_grad(0)) {
      grad_p = at::zeros({batch, n, c}, grad.options());
      AT_DISPATCH_FLOATING_TYPES(grad.scalar_type(), "gather_add_backward", [&] {
        scatter_add_kernel<scalar_t>(grad.data_ptr<scalar_t>(), idx.data_ptr<std::int64_t>(),
                                     grad_p.data_ptr<scalar_t>(), batch, n, m, k, c);
      });
    }
    if (ctx->needs_input_grad(1)) grad_q = grad.sum(2);
    return {grad_p, grad_q, at::Tensor()};
  }
};

}  // namespace

at::Tensor gather_add(const at::Tensor& per_neighbour, const at::Tensor& per_centre, const at::Tensor& idx,
                      bool relu) {
  TORCH_CHECK(per_neighbour.dim() == 3 && per_centre.dim() == 3 && idx.dim() == 3 &&
                  per_neighbour.size(0) == idx.size(0) && per_centre.size(0) == idx.size(0) &&
                  per_centre.size(1) == idx.size(1) && per_neighbour.size(2) == per_centre.size(2),
              "gather_add: per_neighbour [B,N,C], per_centre [B,M,C] and idx [B,M,K] do not match: ",
              per_neighbour.sizes(), ", ", per_centre.sizes(), ", ", idx.sizes());
  TORCH_CHECK(idx.scalar_type() == at::kLong, "gather_add: idx must be int64");
  TORCH_CHECK(per_neighbour.scalar_type() == per_centre.scalar_type(), "gather_add: dtypes differ");
  if (per_neighbour.size(1) > 0 && idx.numel() > 0) {
    const auto [lo, hi] = at::aminmax(idx);
    TORCH_CHECK(lo.item<std::int64_t>() >= 0 && hi.item<std::int64_t>() < per_neighbour.size(1),
                "gather_add: idx out of range [0,", per_neighbour.size(1), ")");
  }
  const at::Tensor p = per_neighbour.contiguous(), q = per_centre.contiguous(), i = idx.contiguous();
  const bool needs_grad = at::GradMode::is_enabled() && (p.requires_grad() || q.requires_grad());
  if (!needs_grad) return gather_add_forward(p, q, i, relu);
  TORCH_CHECK(!relu, "gather_add: the fused ReLU is for inference only");
  return GatherAdd::apply(p, q, i);
}

}  // namespace sceneflow::nn::detail
