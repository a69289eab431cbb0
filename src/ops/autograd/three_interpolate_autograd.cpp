#include "autograd_functions.hpp"

#include "../op_kernels.hpp"

#include <ATen/ATen.h>
#include <torch/csrc/autograd/custom_function.h>

namespace sceneflow::ops::detail {

namespace {

// Gradient w.r.t. the features only; the weights depend on the coordinates, which are constants here as in the
// original three_interpolate. First-order gradient only.
class ThreeInterpolateFunction : public torch::autograd::Function<ThreeInterpolateFunction> {
 public:
  static at::Tensor forward(torch::autograd::AutogradContext* ctx, const at::Tensor& features, const at::Tensor& idx,
                            const at::Tensor& weight) {
    ctx->save_for_backward({idx, weight});
    ctx->saved_data["m"] = features.size(1);
    if (idx.numel() == 0 || features.size(2) == 0) {
      return at::zeros({features.size(0), idx.size(1), features.size(2)}, features.options());
    }
    return dispatch(three_interpolate_kernels(), features.device().type(), &aten_fallback::three_interpolate, features,
                    idx, weight);
  }

  static torch::autograd::variable_list backward(torch::autograd::AutogradContext* ctx,
                                                 torch::autograd::variable_list grad_outputs) {
    const auto saved = ctx->get_saved_variables();
    const auto m = ctx->saved_data["m"].toInt();
    const auto grad_out = grad_outputs[0].contiguous();
    at::Tensor grad_features;
    if (grad_out.numel() == 0 || saved[0].numel() == 0) {
      grad_features = at::zeros({grad_out.size(0), m, grad_out.size(2)}, grad_out.options());
    } else {
      grad_features = dispatch(three_interpolate_backward_kernels(), grad_out.device().type(),
                               &aten_fallback::three_interpolate_backward, grad_out, saved[0], saved[1], m);
    }
    return {grad_features, at::Tensor(), at::Tensor()};
  }
};

}  // namespace

at::Tensor three_interpolate_autograd(const at::Tensor& features, const at::Tensor& idx, const at::Tensor& weight) {
  return ThreeInterpolateFunction::apply(features, idx, weight);
}

}  // namespace sceneflow::ops::detail
