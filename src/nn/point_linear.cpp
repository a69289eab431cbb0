#include "point_linear.hpp"

#include <ATen/ATen.h>
#include <ATen/Parallel.h>
#include <torch/csrc/autograd/custom_function.h>

namespace sceneflow::nn::detail {
namespace {

// [R,C] row-major is exactly the channels-last layout of an NCHW tensor [1,C,R,1].
at::Tensor as_image(const at::Tensor& rows) {
  return rows.view({1, rows.size(0), 1, rows.size(1)}).permute({0, 3, 1, 2});
}

at::Tensor as_rows(const at::Tensor& image) {
  // [1,C,R,1] channels-last -> [R,C]; a view when oneDNN returned channels-last, a copy otherwise.
  return image.permute({0, 2, 3, 1}).reshape({image.size(2), image.size(1)});
}

at::Tensor onednn_forward(const at::Tensor& x, const at::Tensor& w, const at::Tensor& b) {
  const at::Tensor y =
      at::mkldnn_convolution(as_image(x), w.view({w.size(0), w.size(1), 1, 1}), b, {0, 0}, {1, 1}, {1, 1}, 1);
  // detach(): the same memory without the view relation, so that callers may run ReLU in place on it.
  return as_rows(y).contiguous().detach();
}

class OneDnnPointLinear : public torch::autograd::Function<OneDnnPointLinear> {
 public:
  static at::Tensor forward(torch::autograd::AutogradContext* ctx, const at::Tensor& x, const at::Tensor& w,
                            const at::Tensor& b) {
    ctx->save_for_backward({x, w});
    return onednn_forward(x, w, b);
  }

  static torch::autograd::variable_list backward(torch::autograd::AutogradContext* ctx,
                                                 torch::autograd::variable_list grads) {
    const auto saved = ctx->get_saved_variables();
    const at::Tensor& x = saved[0];
    const at::Tensor& w = saved[1];
    const at::Tensor gy = grads[0].contiguous();
    const std::array<bool, 3> mask{ctx->needs_input_grad(0), ctx->needs_input_grad(1), ctx->needs_input_grad(2)};
    if (!mask[0] && !mask[1] && !mask[2]) return {at::Tensor(), at::Tensor(), at::Tensor()};
    const std::int64_t cout = w.size(0), cin = w.size(1);
    if (at::get_num_threads() > 1) {
      // LibTorch routes this to oneDNN when it runs multi-threaded.
      auto [gx, gw, gb] = at::convolution_backward(as_image(gy), as_image(x), w.view({cout, cin, 1, 1}),
                                                   at::OptionalIntArrayRef(at::IntArrayRef{cout}), {1, 1}, {0, 0},
                                                   {1, 1}, false, {0, 0}, 1, mask);
      return {mask[0] ? as_rows(gx).contiguous() : at::Tensor(), mask[1] ? gw.view({cout, cin}) : at::Tensor(),
              mask[2] ? gb : at::Tensor()};
    }
    // Single-threaded LibTorch would pick its slow im2col path: dx = dy·W is itself a oneDNN 1x1 convolution
    // (weight Wᵀ), dW = dyᵀ·x one GEMM.
    at::Tensor gx, gw, gb;
    if (mask[0]) {
      gx = as_rows(at::mkldnn_convolution(as_image(gy), w.t().contiguous().view({cin, cout, 1, 1}), c10::nullopt,
                                          {0, 0}, {1, 1}, {1, 1}, 1))
               .contiguous();
    }
    if (mask[1]) gw = at::mm(gy.t(), x);
    if (mask[2]) gb = gy.sum(0);
    return {gx, gw, gb};
  }
};

}  // namespace

at::Tensor point_linear(const at::Tensor& x, const at::Tensor& w, const at::Tensor& b) {
  TORCH_CHECK(x.dim() == 2 && w.dim() == 2 && x.size(1) == w.size(1), "point_linear: x must be [R,", w.size(1),
              "], got ", x.sizes());
  const bool onednn = at::hasMKLDNN() && x.device().is_cpu() && x.scalar_type() == at::kFloat &&
                      w.scalar_type() == at::kFloat && x.size(0) >= 64 && x.is_contiguous();
  if (!onednn) return at::linear(x, w, b).contiguous();
  if (!at::GradMode::is_enabled() || !(x.requires_grad() || w.requires_grad() || b.requires_grad())) {
    return onednn_forward(x, w.contiguous(), b.contiguous());
  }
  return OneDnnPointLinear::apply(x, w.contiguous(), b.contiguous());
}

}  // namespace sceneflow::nn::detail
