#include "knn_kernel.hpp"

#include "../op_kernels.hpp"

#include <ATen/ATen.h>
#include <ATen/Parallel.h>

#include <nanoflann.hpp>

#include <algorithm>
#include <cstdint>
#include <limits>
#include <memory>
#include <tuple>
#include <vector>

namespace sceneflow::ops::detail {

namespace {

// (d, i) orders before (d_other, i_other): smaller distance, then lower index. This total order makes the result
// independent of the order in which candidates are visited, so brute force and kd-tree agree exactly.
template <class T>
inline bool before(T d, std::int64_t i, T d_other, std::int64_t i_other) {
  return d < d_other || (d == d_other && i < i_other);
}

// The k best (distance, index) pairs seen so far, ascending in the order above, written straight into the output
// rows. Also serves as a nanoflann result set (full / worstDist / addPoint).
template <class T>
class NearestK {
 public:
  NearestK(std::int64_t k, T* dist2, std::int64_t* idx) : k_(k), dist2_(dist2), idx_(idx) {}

  bool full() const { return count_ == k_; }
  std::int64_t size() const { return count_; }

  // nanoflann visits a candidate only if its distance is strictly below worstDist(), and prunes subtrees whose
  // bound exceeds it. Reporting the worst distance with a little slack lets candidates at exactly the worst
  // distance (ties, which may carry a lower index) and bounds rounded up by a few ulps through; addPoint then
  // applies the exact order.
  T worstDist() const {
    if (!full()) return std::numeric_limits<T>::infinity();
    const T worst = dist2_[k_ - 1];
    return worst + worst * (16 * std::numeric_limits<T>::epsilon()) + std::numeric_limits<T>::min();
  }

  bool addPoint(T d, std::uint32_t index) {
    insert(d, static_cast<std::int64_t>(index));
    return true;
  }

  void insert(T d, std::int64_t index) {
    std::int64_t pos;
    if (count_ < k_) {
      pos = count_++;
    } else {
      if (!before(d, index, dist2_[k_ - 1], idx_[k_ - 1])) return;
      pos = k_ - 1;
    }
    while (pos > 0 && before(d, index, dist2_[pos - 1], idx_[pos - 1])) {
      dist2_[pos] = dist2_[pos - 1];
      idx_[pos] = idx_[pos - 1];
      --pos;
    }
    dist2_[pos] = d;
    idx_[pos] = index;
  }

  // N < k: the missing slots repeat the farthest neighbour found.
  void fill_missing() {
    for (std::int64_t j = count_; j < k_; ++j) {
      dist2_[j] = dist2_[count_ - 1];
      idx_[j] = idx_[count_ - 1];
    }
  }

 private:
  std::int64_t k_;
  T* dist2_;
  std::int64_t* idx_;
  std::int64_t count_ = 0;
};

// Grain for parallel_for over queries, aiming at ~64k units of work per task.
std::int64_t query_grain(std::int64_t work_per_query) {
  return std::max<std::int64_t>(1, 65536 / std::max<std::int64_t>(1, work_per_query));
}

template <class T>
void brute_force(const at::Tensor& query, const at::Tensor& ref, std::int64_t k, at::Tensor& dist2, at::Tensor& idx) {
  const auto batch = query.size(0);
  const auto m = query.size(1);
  const auto n = ref.size(1);
  const T* q_ptr = query.data_ptr<T>();
  const T* r_ptr = ref.data_ptr<T>();
  T* d_out = dist2.data_ptr<T>();
  std::int64_t* i_out = idx.data_ptr<std::int64_t>();
  // Reference clouds in structure-of-arrays form so the distance loop below vectorises.
  std::vector<T> soa(static_cast<std::size_t>(batch * n * 3));
  for (std::int64_t b = 0; b < batch; ++b) {
    for (std::int64_t i = 0; i < n; ++i) {
      for (int c = 0; c < 3; ++c) soa[(b * 3 + c) * n + i] = r_ptr[(b * n + i) * 3 + c];
    }
  }
  at::parallel_for(0, batch * m, query_grain(n), [&](std::int64_t begin, std::int64_t end) {
    std::vector<T> dist(static_cast<std::size_t>(n));
    for (std::int64_t q = begin; q < end; ++q) {
      const auto b = q / m;
      const T* __restrict__ x = soa.data() + (b * 3 + 0) * n;
      const T* __restrict__ y = soa.data() + (b * 3 + 1) * n;
      const T* __restrict__ z = soa.data() + (b * 3 + 2) * n;
      T* __restrict__ d = dist.data();
      const T qx = q_ptr[q * 3];
      const T qy = q_ptr[q * 3 + 1];
      const T qz = q_ptr[q * 3 + 2];
      for (std::int64_t i = 0; i < n; ++i) {
        const T dx = qx - x[i];
        const T dy = qy - y[i];
        const T dz = qz - z[i];
        d[i] = dx * dx + dy * dy + dz * dz;
      }
      NearestK<T> best(k, d_out + q * k, i_out + q * k);
      const std::int64_t first = std::min(k, n);
      for (std::int64_t i = 0; i < first; ++i) best.insert(d[i], i);
      // Visiting in index order, a candidate equal to the current worst never wins, so a strict test suffices.
      T worst = d_out[q * k + first - 1];
      for (std::int64_t i = first; i < n; ++i) {
        if (d[i] < worst) {
          best.insert(d[i], i);
          worst = d_out[q * k + k - 1];
        }
      }
      best.fill_missing();
    }
  });
}

template <class T>
struct CloudAdaptor {
  const T* points;
  std::size_t n;
  std::size_t kdtree_get_point_count() const { return n; }
  T kdtree_get_pt(std::size_t i, std::size_t dim) const { return points[3 * i + dim]; }
  template <class BoundingBox>
  bool kdtree_get_bbox(BoundingBox& /*unused*/) const {
    return false;
  }
};

template <class T>
using KdTree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<T, CloudAdaptor<T>, T>, CloudAdaptor<T>,
                                                   3, std::uint32_t>;

constexpr std::size_t kLeafSize = 16;

template <class T>
void kd_tree(const at::Tensor& query, const at::Tensor& ref, std::int64_t k, at::Tensor& dist2, at::Tensor& idx) {
  const auto batch = query.size(0);
  const auto m = query.size(1);
  const auto n = ref.size(1);
  const T* q_ptr = query.data_ptr<T>();
  const T* r_ptr = ref.data_ptr<T>();
  T* d_out = dist2.data_ptr<T>();
  std::int64_t* i_out = idx.data_ptr<std::int64_t>();
  std::vector<CloudAdaptor<T>> clouds(static_cast<std::size_t>(batch));
  std::vector<std::unique_ptr<KdTree<T>>> trees(static_cast<std::size_t>(batch));
  for (std::int64_t b = 0; b < batch; ++b) clouds[b] = {r_ptr + b * n * 3, static_cast<std::size_t>(n)};
  at::parallel_for(0, batch, 1, [&](std::int64_t begin, std::int64_t end) {
    for (std::int64_t b = begin; b < end; ++b) {
      trees[b] = std::make_unique<KdTree<T>>(3, clouds[b], nanoflann::KDTreeSingleIndexAdaptorParams(kLeafSize));
    }
  });
  const nanoflann::SearchParams params(/*checks_IGNORED_=*/0, /*eps_=*/0.0F, /*sorted_=*/true);
  // A query costs roughly log2(N) + k node visits; the exact figure only sets the task size.
  at::parallel_for(0, batch * m, query_grain(64 + 8 * k), [&](std::int64_t begin, std::int64_t end) {
    for (std::int64_t q = begin; q < end; ++q) {
      NearestK<T> best(k, d_out + q * k, i_out + q * k);
      trees[q / m]->findNeighbors(best, q_ptr + q * 3, params);
      best.fill_missing();
    }
  });
}

std::tuple<at::Tensor, at::Tensor> allocate(const at::Tensor& query, std::int64_t k) {
  return {at::empty({query.size(0), query.size(1), k}, query.options()),
          at::empty({query.size(0), query.size(1), k}, query.options().dtype(at::kLong))};
}

std::tuple<at::Tensor, at::Tensor> knn_cpu(const at::Tensor& query, const at::Tensor& ref, std::int64_t k) {
  return knn_cpu_uses_kd_tree(query.size(1), ref.size(1), k) ? knn_cpu_kd_tree(query, ref, k)
                                                             : knn_cpu_brute_force(query, ref, k);
}

const KernelRegistrar<KnnKernel> kRegistrar(knn_kernels(), c10::DeviceType::CPU, &knn_cpu);

}  // namespace

bool knn_cpu_uses_kd_tree(std::int64_t m, std::int64_t n, std::int64_t k) {
  const bool enough_queries = m >= kKnnKdTreeMinQueries || (k >= kKnnLargeK && m >= kKnnKdTreeMinQueriesLargeK);
  return n >= kKnnKdTreeMinRefPoints && enough_queries &&
         n <= static_cast<std::int64_t>(std::numeric_limits<std::uint32_t>::max());
}

std::tuple<at::Tensor, at::Tensor> knn_cpu_brute_force(const at::Tensor& query, const at::Tensor& ref, std::int64_t k) {
  at::Tensor dist2;
  at::Tensor idx;
  std::tie(dist2, idx) = allocate(query, k);
  AT_DISPATCH_FLOATING_TYPES(query.scalar_type(), "knn_cpu_brute_force",
                             [&] { brute_force<scalar_t>(query, ref, k, dist2, idx); });
  return {dist2, idx};
}

std::tuple<at::Tensor, at::Tensor> knn_cpu_kd_tree(const at::Tensor& query, const at::Tensor& ref, std::int64_t k) {
  at::Tensor dist2;
  at::Tensor idx;
  std::tie(dist2, idx) = allocate(query, k);
  AT_DISPATCH_FLOATING_TYPES(query.scalar_type(), "knn_cpu_kd_tree",
                             [&] { kd_tree<scalar_t>(query, ref, k, dist2, idx); });
  return {dist2, idx};
}

}  // namespace sceneflow::ops::detail
