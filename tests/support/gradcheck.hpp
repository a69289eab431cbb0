#pragma once

// Numeric gradient check: compares the autograd gradient of L(x) = sum(f(x) * probe), probe a fixed random
// tensor, with central differences (L(x + eps e_i) - L(x - eps e_i)) / (2 eps) for every element i of x.

#include <ATen/ATen.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <random>

namespace sceneflow::test {

struct GradcheckResult {
  double max_abs_error = 0;  ///< largest |autograd - numeric| over the elements of x
  double max_abs_grad = 0;   ///< largest |numeric| (shows the check was not trivially zero)
};

/// x: float64 CPU tensor (copied; the caller's tensor is untouched). f must be differentiable w.r.t. x.
inline GradcheckResult numeric_gradcheck(const std::function<at::Tensor(const at::Tensor&)>& f, const at::Tensor& x,
                                         double eps = 1e-6, std::uint32_t seed = 7) {
  auto input = x.detach().clone().contiguous();
  const auto probe_shape = f(input).sizes().vec();
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto probe = at::empty(probe_shape, at::kDouble);
  for (std::int64_t i = 0; i < probe.numel(); ++i) probe.data_ptr<double>()[i] = u(rng);
  const auto loss = [&](const at::Tensor& v) { return (f(v) * probe).sum().item<double>(); };

  auto tracked = input.clone().set_requires_grad(true);
  (f(tracked) * probe).sum().backward();
  const auto analytic = tracked.grad().contiguous();

  GradcheckResult result;
  auto* data = input.data_ptr<double>();
  for (std::int64_t i = 0; i < input.numel(); ++i) {
    const double saved = data[i];
    data[i] = saved + eps;
    const double up = loss(input);
    data[i] = saved - eps;
    const double down = loss(input);
    data[i] = saved;
    const double numeric = (up - down) / (2 * eps);
    result.max_abs_error = std::max(result.max_abs_error, std::abs(numeric - analytic.data_ptr<double>()[i]));
    result.max_abs_grad = std::max(result.max_abs_grad, std::abs(numeric));
  }
  return result;
}

}  // namespace sceneflow::test
