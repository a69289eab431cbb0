#include "batch_norm_relu.hpp"

#include <ATen/ATen.h>
#include <ATen/Dispatch.h>
#include <ATen/Parallel.h>
#include <torch/csrc/autograd/custom_function.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "sceneflow/nn/batch_norm_sync.hpp"

namespace sceneflow::nn::detail {
namespace {

constexpr std::int64_t kRowsPerTask = 256;

// Row kernels with non-aliasing pointers, so that GCC vectorises them without runtime alias checks.
template <typename T>
void add_shifted_moments(const T* __restrict__ row, const T* __restrict__ shift, T* __restrict__ acc_d,
                         T* __restrict__ acc_d2, std::int64_t c) {
  for (std::int64_t ch = 0; ch < c; ++ch) {
    const T d = row[ch] - shift[ch];
    acc_d[ch] += d;
    acc_d2[ch] += d * d;
  }
}

template <typename T>
void affine_row(const T* __restrict__ in, const T* __restrict__ scale, const T* __restrict__ shift, T* __restrict__ out,
                std::int64_t c, bool relu) {
  if (relu) {
    for (std::int64_t ch = 0; ch < c; ++ch) out[ch] = std::max(in[ch] * scale[ch] + shift[ch], T(0));
  } else {
    for (std::int64_t ch = 0; ch < c; ++ch) out[ch] = in[ch] * scale[ch] + shift[ch];
  }
}

// The ReLU mask is recomputed from x with the forward's exact expression (x·scale + shift > 0), which
// saves reading y in both backward passes.
template <typename T>
void backward_sums_row(const T* __restrict__ g, const T* __restrict__ x, const T* __restrict__ scale,
                       const T* __restrict__ shift, const T* __restrict__ mean, T* __restrict__ acc_g,
                       T* __restrict__ acc_gx, std::int64_t c, bool relu) {
  if (relu) {
    for (std::int64_t ch = 0; ch < c; ++ch) {
      // Both operands loaded up front, so the select becomes a vector blend.
      const T gr = g[ch];
      const T gv = x[ch] * scale[ch] + shift[ch] > T(0) ? gr : T(0);
      acc_g[ch] += gv;
      acc_gx[ch] += gv * (x[ch] - mean[ch]);
    }
  } else {
    for (std::int64_t ch = 0; ch < c; ++ch) {
      acc_g[ch] += g[ch];
      acc_gx[ch] += g[ch] * (x[ch] - mean[ch]);
    }
  }
}

template <typename T>
void backward_dx_row(const T* __restrict__ g, const T* __restrict__ x, const T* __restrict__ scale,
                     const T* __restrict__ shift, const T* __restrict__ mean, const T* __restrict__ a,
                     const T* __restrict__ m, const T* __restrict__ k, T* __restrict__ out, std::int64_t c, bool relu) {
  if (relu) {
    for (std::int64_t ch = 0; ch < c; ++ch) {
      const T gr = g[ch];
      const T gv = x[ch] * scale[ch] + shift[ch] > T(0) ? gr : T(0);
      out[ch] = a[ch] * (gv - m[ch] - (x[ch] - mean[ch]) * k[ch]);
    }
  } else {
    for (std::int64_t ch = 0; ch < c; ++ch) out[ch] = a[ch] * (g[ch] - m[ch] - (x[ch] - mean[ch]) * k[ch]);
  }
}

// Per-channel sums over row blocks, one partial per block (summed in double afterwards): deterministic for a
// given shape, whatever the thread count.
template <typename T, typename RowOp>
std::vector<double> column_sums(std::int64_t rows, std::int64_t c, std::int64_t width, const RowOp& row_op) {
  const std::int64_t tasks = (rows + kRowsPerTask - 1) / kRowsPerTask;
  std::vector<T> partial(static_cast<std::size_t>(tasks * width * c), T(0));
  at::parallel_for(0, tasks, 1, [&](std::int64_t begin, std::int64_t end) {
    for (std::int64_t t = begin; t < end; ++t) {
      T* acc = partial.data() + t * width * c;
      const std::int64_t r1 = std::min(rows, (t + 1) * kRowsPerTask);
      for (std::int64_t r = t * kRowsPerTask; r < r1; ++r) row_op(r, acc);
    }
  });
  std::vector<double> total(static_cast<std::size_t>(width * c), 0.0);
  for (std::int64_t t = 0; t < tasks; ++t) {
    for (std::int64_t i = 0; i < width * c; ++i) total[i] += static_cast<double>(partial[t * width * c + i]);
  }
  return total;
}

// Per-channel batch mean and biased variance of x [R,C] in one pass over data shifted by the first row (the
// "shifted data" algorithm), so that E[d²] - E[d]² does not cancel when |mean| >> std; block partials in T,
// totals in double. With a synchroniser they are the moments of the rows of every process, combined as in
// Chan et al.'s parallel algorithm (a sum of counts and means, then of the centred second moments), and
// `rows` becomes the global row count.
template <typename T>
void batch_moments(const T* px, std::int64_t& rows, std::int64_t c, BatchNormSync* sync, std::vector<double>& mean,
                   std::vector<double>& var) {
  std::vector<T> shift_by(px, px + c);
  const std::vector<double> sums = column_sums<T>(
      rows, c, 2, [&](std::int64_t r, T* acc) { add_shifted_moments(px + r * c, shift_by.data(), acc, acc + c, c); });
  mean.assign(static_cast<std::size_t>(c), 0.0);
  var.assign(static_cast<std::size_t>(c), 0.0);
  const auto n = static_cast<double>(rows);
  for (std::int64_t ch = 0; ch < c; ++ch) {
    const double d_mean = sums[ch] / n;
    mean[ch] = static_cast<double>(shift_by[ch]) + d_mean;
    var[ch] = std::max(0.0, sums[c + ch] / n - d_mean * d_mean);
  }
  if (sync == nullptr) return;
  std::vector<double> first(static_cast<std::size_t>(c + 1));
  first[0] = n;
  for (std::int64_t ch = 0; ch < c; ++ch) first[ch + 1] = mean[ch] * n;
  sync->sum(first);
  const double total = first[0];
  std::vector<double> centred(static_cast<std::size_t>(c));
  for (std::int64_t ch = 0; ch < c; ++ch) {
    const double global_mean = first[ch + 1] / total;
    const double d = mean[ch] - global_mean;
    centred[ch] = var[ch] * n + n * d * d;  // Σ (x - global mean)² over this process's rows
    mean[ch] = global_mean;
  }
  sync->sum(centred);
  for (std::int64_t ch = 0; ch < c; ++ch) var[ch] = std::max(0.0, centred[ch] / total);
  rows = static_cast<std::int64_t>(std::llround(total));
}

// Batch statistics of x [R,C] (see batch_moments; `rows` becomes the global count with a synchroniser) and the
// affine map they give.
template <typename T>
void batch_statistics(const T* px, std::int64_t& rows, std::int64_t c, const T* gamma, const T* beta, double eps,
                      BatchNormSync* sync, T* mean_out, T* invstd_out, T* var_out, T* scale, T* shift) {
  std::vector<double> mean, var;
  batch_moments(px, rows, c, sync, mean, var);
  for (std::int64_t ch = 0; ch < c; ++ch) {
    const T invstd = static_cast<T>(1.0 / std::sqrt(var[ch] + eps));
    mean_out[ch] = static_cast<T>(mean[ch]);
    invstd_out[ch] = invstd;
    var_out[ch] = static_cast<T>(var[ch]);
    scale[ch] = gamma[ch] * invstd;
    shift[ch] = beta[ch] - mean_out[ch] * scale[ch];
  }
}

template <typename T>
void forward_kernel(const at::Tensor& x, const at::Tensor& gamma, const at::Tensor& beta, at::Tensor& y,
                    at::Tensor& mean_out, at::Tensor& invstd_out, at::Tensor& var_out, at::Tensor& scale_out,
                    at::Tensor& shift_out, double eps, bool relu, BatchNormSync* sync, std::int64_t& total_rows) {
  const std::int64_t rows = x.size(0), c = x.size(1);
  const T* px = x.data_ptr<T>();
  T* scale = scale_out.data_ptr<T>();
  T* shift = shift_out.data_ptr<T>();
  total_rows = rows;
  batch_statistics<T>(px, total_rows, c, gamma.data_ptr<T>(), beta.data_ptr<T>(), eps, sync, mean_out.data_ptr<T>(),
                      invstd_out.data_ptr<T>(), var_out.data_ptr<T>(), scale, shift);
  T* py = y.data_ptr<T>();
  at::parallel_for(0, rows, kRowsPerTask, [&](std::int64_t begin, std::int64_t end) {
    for (std::int64_t r = begin; r < end; ++r) affine_row(px + r * c, scale, shift, py + r * c, c, relu);
  });
}

// The sums of a backward pass that the input gradient needs: with a synchroniser, those of every process
// (divided by the global row count); the parameter gradients keep this process's own sums.
std::vector<double> global_sums(const std::vector<double>& local, BatchNormSync* sync) {
  std::vector<double> out = local;
  if (sync != nullptr) sync->sum(out);
  return out;
}

// With g' = g·[y > 0] (or g without ReLU) and x̂ = (x - mean)·invstd:
//   dbeta = Σ g', dgamma = Σ g' x̂, dx = gamma·invstd·(g' - dbeta/R - x̂·dgamma/R).
template <typename T>
void backward_kernel(const at::Tensor& grad, const at::Tensor& x, const at::Tensor& gamma, const at::Tensor& mean_t,
                     const at::Tensor& invstd_t, const at::Tensor& scale_t, const at::Tensor& shift_t, bool relu,
                     BatchNormSync* sync, std::int64_t total_rows, at::Tensor& dx, at::Tensor& dgamma,
                     at::Tensor& dbeta) {
  const std::int64_t rows = x.size(0), c = x.size(1);
  const T* pg = grad.data_ptr<T>();
  const T* px = x.data_ptr<T>();
  const T* mean = mean_t.data_ptr<T>();
  const T* invstd = invstd_t.data_ptr<T>();
  const T* scale = scale_t.data_ptr<T>();
  const T* shift = shift_t.data_ptr<T>();
  const std::vector<double> sums = column_sums<T>(rows, c, 2, [&](std::int64_t r, T* acc) {
    backward_sums_row(pg + r * c, px + r * c, scale, shift, mean, acc, acc + c, c, relu);
  });
  const std::vector<double> all = global_sums(sums, sync);
  const auto n = static_cast<double>(total_rows);
  T* pdg = dgamma.data_ptr<T>();
  T* pdb = dbeta.data_ptr<T>();
  std::vector<T> a(c), k(c), m(c);
  const T* pgam = gamma.data_ptr<T>();
  for (std::int64_t ch = 0; ch < c; ++ch) {
    const double sg = sums[ch], sgx = sums[c + ch] * static_cast<double>(invstd[ch]);  // Σ g' x̂
    pdb[ch] = static_cast<T>(sg);
    pdg[ch] = static_cast<T>(sgx);
    a[ch] = pgam[ch] * invstd[ch];
    m[ch] = static_cast<T>(all[ch] / n);
    k[ch] = static_cast<T>(all[c + ch] * static_cast<double>(invstd[ch]) / n) * invstd[ch];  // applied to (x - mean)
  }
  T* pdx = dx.data_ptr<T>();
  at::parallel_for(0, rows, kRowsPerTask, [&](std::int64_t begin, std::int64_t end) {
    for (std::int64_t r = begin; r < end; ++r) {
      backward_dx_row(pg + r * c, px + r * c, scale, shift, mean, a.data(), m.data(), k.data(), pdx + r * c, c, relu);
    }
  });
}

template <typename T>
void pool_group(const T* __restrict__ x, const T* __restrict__ scale, const T* __restrict__ shift, T* __restrict__ best,
                std::int32_t* __restrict__ arg, std::int64_t k, std::int64_t c) {
  for (std::int64_t ch = 0; ch < c; ++ch) {
    best[ch] = x[ch] * scale[ch] + shift[ch];
    arg[ch] = 0;
  }
  for (std::int64_t j = 1; j < k; ++j) {
    const T* row = x + j * c;
    for (std::int64_t ch = 0; ch < c; ++ch) {
      const T v = row[ch] * scale[ch] + shift[ch];
      const T cur = best[ch];
      const std::int32_t take = v > cur;  // the first maximum wins, as at::max
      best[ch] = std::max(cur, v);
      arg[ch] += take * (static_cast<std::int32_t>(j) - arg[ch]);
    }
  }
}

template <typename T>
void pooled_sums_row(const T* __restrict__ gp, const std::int32_t* __restrict__ arg, const T* __restrict__ x,
                     const T* __restrict__ mean, T* __restrict__ acc_g, T* __restrict__ acc_gx, std::int64_t c) {
  for (std::int64_t ch = 0; ch < c; ++ch) {
    acc_g[ch] += gp[ch];
    acc_gx[ch] += gp[ch] * (x[arg[ch] * c + ch] - mean[ch]);
  }
}

template <typename T>
void pooled_dx_row(const T* __restrict__ gp, const std::int32_t* __restrict__ arg, std::int32_t j,
                   const T* __restrict__ x, const T* __restrict__ mean, const T* __restrict__ a,
                   const T* __restrict__ m, const T* __restrict__ k, T* __restrict__ out, std::int64_t c) {
  for (std::int64_t ch = 0; ch < c; ++ch) {
    const T g = gp[ch];
    const T gv = arg[ch] == j ? g : T(0);
    out[ch] = a[ch] * (gv - m[ch] - (x[ch] - mean[ch]) * k[ch]);
  }
}

// The synchroniser a forward pass used and its global row count, for its backward pass.
void save_sync(torch::autograd::AutogradContext* ctx, BatchNormSync* sync, std::int64_t total_rows) {
  ctx->saved_data["sync"] = static_cast<std::int64_t>(reinterpret_cast<std::intptr_t>(sync));
  ctx->saved_data["rows"] = total_rows;
}

BatchNormSync* saved_sync(torch::autograd::AutogradContext* ctx) {
  return reinterpret_cast<BatchNormSync*>(static_cast<std::intptr_t>(ctx->saved_data["sync"].toInt()));
}

class BatchNormMaxPool : public torch::autograd::Function<BatchNormMaxPool> {
 public:
  static at::Tensor forward(torch::autograd::AutogradContext* ctx, const at::Tensor& x, const at::Tensor& gamma,
                            const at::Tensor& beta, at::Tensor mean, at::Tensor invstd, at::Tensor var,
                            at::Tensor count, double eps, std::int64_t k) {
    const std::int64_t rows = x.size(0), c = x.size(1), groups = rows / k;
    BatchNormSync* sync = current_batch_norm_sync();
    std::int64_t total_rows = rows;
    at::Tensor pooled = at::empty({groups, c}, x.options());
    at::Tensor arg = at::empty({groups, c}, x.options().dtype(at::kInt));
    AT_DISPATCH_FLOATING_TYPES(x.scalar_type(), "batch_norm_max_pool", [&] {
      std::vector<scalar_t> scale(c), shift(c);
      const scalar_t* px = x.data_ptr<scalar_t>();
      batch_statistics<scalar_t>(px, total_rows, c, gamma.data_ptr<scalar_t>(), beta.data_ptr<scalar_t>(), eps, sync,
                                 mean.data_ptr<scalar_t>(), invstd.data_ptr<scalar_t>(), var.data_ptr<scalar_t>(),
                                 scale.data(), shift.data());
      scalar_t* pp = pooled.data_ptr<scalar_t>();
      std::int32_t* pa = arg.data_ptr<std::int32_t>();
      const std::int64_t grain = std::max<std::int64_t>(1, kRowsPerTask / k);
      at::parallel_for(0, groups, grain, [&](std::int64_t begin, std::int64_t end) {
        for (std::int64_t g = begin; g < end; ++g) {
          pool_group(px + g * k * c, scale.data(), shift.data(), pp + g * c, pa + g * c, k, c);
        }
      });
    });
    count.fill_(total_rows);
    ctx->save_for_backward({x, gamma, mean, invstd, arg});
    ctx->saved_data["k"] = k;
    save_sync(ctx, sync, total_rows);
    return pooled;
  }

  static torch::autograd::variable_list backward(torch::autograd::AutogradContext* ctx,
                                                 torch::autograd::variable_list grads) {
    const auto saved = ctx->get_saved_variables();
    const at::Tensor& x = saved[0];
    const at::Tensor& gamma = saved[1];
    const at::Tensor& arg = saved[4];
    const std::int64_t k = ctx->saved_data["k"].toInt();
    const at::Tensor gp = grads[0].contiguous();
    const std::int64_t rows = x.size(0), c = x.size(1), groups = rows / k;
    BatchNormSync* sync = saved_sync(ctx);
    const auto n = static_cast<double>(ctx->saved_data["rows"].toInt());
    at::Tensor dx = at::empty_like(x), dgamma = at::empty_like(gamma), dbeta = at::empty_like(gamma);
    AT_DISPATCH_FLOATING_TYPES(x.scalar_type(), "batch_norm_max_pool_backward", [&] {
      using T = scalar_t;
      const T* px = x.data_ptr<T>();
      const T* pg = gp.data_ptr<T>();
      const std::int32_t* pa = arg.data_ptr<std::int32_t>();
      const T* mean = saved[2].data_ptr<T>();
      const T* invstd = saved[3].data_ptr<T>();
      // The gradient reaches one row per (group, channel): its sums run over the G pooled rows.
      const std::vector<double> sums = column_sums<T>(groups, c, 2, [&](std::int64_t g, T* acc) {
        pooled_sums_row(pg + g * c, pa + g * c, px + g * k * c, mean, acc, acc + c, c);
      });
      const std::vector<double> all = global_sums(sums, sync);
      std::vector<T> a(c), m(c), kk(c);
      const T* pgam = gamma.data_ptr<T>();
      T* pdg = dgamma.data_ptr<T>();
      T* pdb = dbeta.data_ptr<T>();
      for (std::int64_t ch = 0; ch < c; ++ch) {
        const double sg = sums[ch], sgx = sums[c + ch] * static_cast<double>(invstd[ch]);
        pdb[ch] = static_cast<T>(sg);
        pdg[ch] = static_cast<T>(sgx);
        a[ch] = pgam[ch] * invstd[ch];
        m[ch] = static_cast<T>(all[ch] / n);
        kk[ch] = static_cast<T>(all[c + ch] * static_cast<double>(invstd[ch]) / n) * invstd[ch];
      }
      T* pdx = dx.data_ptr<T>();
      const std::int64_t grain = std::max<std::int64_t>(1, kRowsPerTask / k);
      at::parallel_for(0, groups, grain, [&](std::int64_t begin, std::int64_t end) {
        for (std::int64_t g = begin; g < end; ++g) {
          for (std::int64_t j = 0; j < k; ++j) {
            const std::int64_t r = g * k + j;
            pooled_dx_row(pg + g * c, pa + g * c, static_cast<std::int32_t>(j), px + r * c, mean, a.data(), m.data(),
                          kk.data(), pdx + r * c, c);
          }
        }
      });
    });
    return {dx, dgamma, dbeta, at::Tensor(), at::Tensor(), at::Tensor(), at::Tensor(), at::Tensor(), at::Tensor()};
  }
};

class BatchNormRelu : public torch::autograd::Function<BatchNormRelu> {
 public:
  static at::Tensor forward(torch::autograd::AutogradContext* ctx, const at::Tensor& x, const at::Tensor& gamma,
                            const at::Tensor& beta, at::Tensor mean, at::Tensor invstd, at::Tensor var,
                            at::Tensor count, double eps, bool relu) {
    BatchNormSync* sync = current_batch_norm_sync();
    std::int64_t total_rows = x.size(0);
    at::Tensor y = at::empty_like(x);
    at::Tensor scale = at::empty_like(mean), shift = at::empty_like(mean);
    AT_DISPATCH_FLOATING_TYPES(x.scalar_type(), "batch_norm_relu", [&] {
      forward_kernel<scalar_t>(x, gamma, beta, y, mean, invstd, var, scale, shift, eps, relu, sync, total_rows);
    });
    count.fill_(total_rows);
    ctx->save_for_backward({x, gamma, mean, invstd, scale, shift});
    ctx->saved_data["relu"] = relu;
    save_sync(ctx, sync, total_rows);
    return y;
  }

  static torch::autograd::variable_list backward(torch::autograd::AutogradContext* ctx,
                                                 torch::autograd::variable_list grads) {
    const auto saved = ctx->get_saved_variables();
    const at::Tensor& x = saved[0];
    const at::Tensor& gamma = saved[1];
    const bool relu = ctx->saved_data["relu"].toBool();
    const at::Tensor grad = grads[0].contiguous();
    at::Tensor dx = at::empty_like(x), dgamma = at::empty_like(gamma), dbeta = at::empty_like(gamma);
    AT_DISPATCH_FLOATING_TYPES(x.scalar_type(), "batch_norm_relu_backward", [&] {
      backward_kernel<scalar_t>(grad, x, gamma, saved[2], saved[3], saved[4], saved[5], relu, saved_sync(ctx),
                                ctx->saved_data["rows"].toInt(), dx, dgamma, dbeta);
    });
    return {dx, dgamma, dbeta, at::Tensor(), at::Tensor(), at::Tensor(), at::Tensor(), at::Tensor(), at::Tensor()};
  }
};

void update_running(at::Tensor& running_mean, at::Tensor& running_var, const at::Tensor& mean, const at::Tensor& var,
                    double momentum, std::int64_t rows) {
  at::NoGradGuard no_grad;
  // The running variance tracks the unbiased estimate, as PyTorch and TF's fused batch norm do.
  running_mean.mul_(1.0 - momentum).add_(mean, momentum);
  running_var.mul_(1.0 - momentum).add_(var, momentum * static_cast<double>(rows) / static_cast<double>(rows - 1));
}

}  // namespace

at::Tensor batch_norm_relu(const at::Tensor& x, const at::Tensor& gamma, const at::Tensor& beta,
                           at::Tensor& running_mean, at::Tensor& running_var, double momentum, double eps, bool relu) {
  TORCH_CHECK(x.dim() == 2 && x.size(0) >= 2 && x.size(1) == gamma.size(0), "batch_norm_relu: x must be [R>=2,",
              gamma.size(0),
              "] (batch norm needs more than one value per "
              "channel), got ",
              x.sizes());
  const at::Tensor input = x.contiguous();
  at::Tensor mean = at::empty({input.size(1)}, input.options());
  at::Tensor invstd = at::empty({input.size(1)}, input.options());
  at::Tensor var = at::empty({input.size(1)}, input.options());
  at::Tensor count = at::empty({1}, input.options().dtype(at::kLong));
  at::Tensor y =
      BatchNormRelu::apply(input, gamma.contiguous(), beta.contiguous(), mean, invstd, var, count, eps, relu);
  update_running(running_mean, running_var, mean, var, momentum, count.item<std::int64_t>());
  return y;
}

at::Tensor batch_norm_max_pool(const at::Tensor& x, const at::Tensor& gamma, const at::Tensor& beta,
                               at::Tensor& running_mean, at::Tensor& running_var, double momentum, double eps,
                               std::int64_t k) {
  TORCH_CHECK(x.dim() == 2 && x.size(0) >= 2 && x.size(1) == gamma.size(0) && k >= 1 && x.size(0) % k == 0,
              "batch_norm_max_pool: x must be [G*K (>= 2), ", gamma.size(0), "] with K = ", k, ", got ", x.sizes());
  const at::Tensor input = x.contiguous();
  const std::int64_t c = input.size(1);
  at::Tensor mean = at::empty({c}, input.options()), invstd = at::empty({c}, input.options());
  at::Tensor var = at::empty({c}, input.options());
  at::Tensor count = at::empty({1}, input.options().dtype(at::kLong));
  at::Tensor pooled =
      BatchNormMaxPool::apply(input, gamma.contiguous(), beta.contiguous(), mean, invstd, var, count, eps, k);
  update_running(running_mean, running_var, mean, var, momentum, count.item<std::int64_t>());
  return pooled;
}

}  // namespace sceneflow::nn::detail

namespace sceneflow::nn {

namespace {
thread_local BatchNormSync* current_sync = nullptr;
}  // namespace

BatchNormSyncScope::BatchNormSyncScope(BatchNormSync* sync) : previous_(current_sync) { current_sync = sync; }
BatchNormSyncScope::~BatchNormSyncScope() { current_sync = previous_; }
BatchNormSync* current_batch_norm_sync() { return current_sync; }

}  // namespace sceneflow::nn
