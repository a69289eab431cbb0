#pragma once

// Device dispatch for the point ops.
//
// Each op keeps one KernelTable with a slot per c10::DeviceType. Device-specific translation units
// (cpu/<op>_kernel.cpp today, cuda/<op>_kernel.cu later) fill their slot from a static KernelRegistrar when the
// library is loaded; the op file (<op>.cpp) checks the inputs, looks the slot up for the input device and, when it
// is empty, runs the ATen-only fallback (fallback/<op>_fallback.cpp), which works on any device. Adding a device
// therefore means adding files, never #ifdefs in shared ones.
//
// We use this small table rather than TORCH_LIBRARY registrations because the ops are called from C++ only: it
// keeps the exact C++ signatures (no schema strings, no boxing), adds no dispatcher overhead per call, and keeps
// autograd as plain torch::autograd::Function classes. Like dispatcher registrations, the registrars live in
// otherwise unreferenced object files, so src/ops/CMakeLists.txt links the archive whole (WHOLE_ARCHIVE) and
// test_ops checks that the CPU slots are filled.

#include <c10/core/DeviceType.h>

#include <array>
#include <cstddef>

namespace sceneflow::ops::detail {

template <class Fn>
class KernelTable {
 public:
  void set(c10::DeviceType device, Fn* fn) { slots_[slot(device)] = fn; }
  /// The registered kernel for `device`, or nullptr when that device has none.
  Fn* find(c10::DeviceType device) const { return slots_[slot(device)]; }

 private:
  static std::size_t slot(c10::DeviceType device) { return static_cast<std::size_t>(device); }
  std::array<Fn*, static_cast<std::size_t>(c10::COMPILE_TIME_MAX_DEVICE_TYPES)> slots_{};
};

/// Fills one slot of a table during static initialisation: `static KernelRegistrar<F> r(table(), kCPU, &f);`.
template <class Fn>
struct KernelRegistrar {
  KernelRegistrar(KernelTable<Fn>& table, c10::DeviceType device, Fn* fn) { table.set(device, fn); }
};

}  // namespace sceneflow::ops::detail
