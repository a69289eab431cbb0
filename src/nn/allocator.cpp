#include "sceneflow/nn/allocator.hpp"

#include <ATen/Parallel.h>
#include <dlfcn.h>

#include <algorithm>
#include <climits>
#include <thread>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace sceneflow::nn {

bool configure_allocator() {
#if defined(__GLIBC__)
  // M_MMAP_THRESHOLD caps at 32 MiB on 64-bit glibc, below many activation tensors, so mmap is switched
  // off altogether; every block then comes from the heap, which is never trimmed.
  const bool no_mmap = mallopt(M_MMAP_MAX, 0) == 1;
  const bool no_trim = mallopt(M_TRIM_THRESHOLD, INT_MAX) == 1;
  return no_mmap && no_trim;
#else
  return false;
#endif
}

void configure_threads(int threads) {
  if (threads <= 0) threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  at::set_num_threads(threads);
  using SetThreads = void (*)(int);
  if (auto set_blas = reinterpret_cast<SetThreads>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads"))) set_blas(1);
}

}  // namespace sceneflow::nn
