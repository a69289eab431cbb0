#include "sceneflow/nn/motion_gate.hpp"

#include <ATen/ATen.h>

namespace sceneflow::nn {

at::Tensor hard_gated(const at::Tensor& flow, const at::Tensor& gate_logit, double threshold) {
  const at::Tensor open = at::sigmoid(gate_logit.to(flow.device())) >= threshold;
  return flow * open.unsqueeze(-1).to(flow.scalar_type());
}

}  // namespace sceneflow::nn
