#include "sceneflow/nn/allocator.hpp"

#include <climits>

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

}  // namespace sceneflow::nn
