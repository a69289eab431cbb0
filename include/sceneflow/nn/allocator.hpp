#pragma once
/// Process-wide memory-allocator tuning for model training and inference on the CPU.

namespace sceneflow::nn {

/// Keeps freed memory in the process instead of handing it back to the kernel (glibc mallopt: no mmap for
/// large blocks, no trimming of the heap top). A forward/backward pass frees and re-allocates the same large
/// activation buffers every step; returned pages are faulted in again at ~10 µs per 4 KiB page on a VM, which
/// can cost more than the arithmetic. Call once at program start, before the first allocation of a model.
/// A no-op where glibc's mallopt is unavailable. Returns true when the settings were applied.
bool configure_allocator();

/// Runs LibTorch's intra-op work on `threads` threads (<= 0: one per hardware thread) and pins OpenBLAS, when it
/// is the BLAS, to one thread: its own pool busy beside LibTorch's OpenMP threads makes small GEMMs several times
/// slower on few cores, and LibTorch already parallelises over the batch.
void configure_threads(int threads);

}  // namespace sceneflow::nn
