#include "autograd_functions.hpp"

#include "../op_kernels.hpp"

#include <ATen/ATen.h>
#include <torch/csrc/autograd/custom_function.h>

namespace sceneflow::ops::detail {

namespace {

// First-order gradient only: the backward kernel's result is not itself tracked.
class GatherPointsFunction : public torch::autograd::Function<GatherPointsFunction> {
 public:
  static at::Tensor forward(torch::autograd::AutogradContext* ctx, const at::Tensor& features, const at::Tensor& idx) {
    ctx->save_for_backward({idx});
    ctx->saved_data["n"] = features.size(1);
    if (idx.numel() == 0 || features.size(2) == 0) {
      return at::zeros({features.size(0), idx.size(1), features.size(2)}, features.options());
    }
    return dispatch(gather_points_kernels(), features.device().type(), &aten_fallback::gather_points, features, idx);
  }

  static torch::autograd::variable_list backward(torch::autograd::AutogradContext* ctx,
                                                 torch::autograd::variable_list grad_outputs) {
    const auto idx = ctx->get_saved_variables()[0];
    const auto n = ctx->saved_data["n"].toInt();
    const auto grad_out = grad_outputs[0].contiguous();
    at::Tensor grad_features;
    if (grad_out.numel() == 0) {
      grad_features = at::zeros({grad_out.size(0), n, grad_out.size(2)}, grad_out.options());
    } else {
      grad_features = dispatch(gather_points_backward_kernels(), grad_out.device().type(),
                               &aten_fallback::gather_points_backward, grad_out, idx, n);
    }
    return {grad_features, at::Tensor()};
  }
};

}  // namespace

at::Tensor gather_points_autograd(const at::Tensor& features, const at::Tensor& idx) {
  return GatherPointsFunction::apply(features, idx);
}

}  // namespace sceneflow::ops::detail
