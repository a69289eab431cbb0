#pragma once
/// What the results were computed on: floating-point results of the vectorised kernels depend on the CPU's
/// instruction set, so reports record it beside the thread count.

#include <string>
#include <vector>

namespace sceneflow::core {

struct CpuInfo {
  std::string model;                  ///< "model name" of /proc/cpuinfo ("unknown" where unreadable)
  std::vector<std::string> features;  ///< the vector extensions present, of sse4_2 avx avx2 fma avx512f avx512_vnni
};

/// Parses the text of /proc/cpuinfo (its first processor entry).
CpuInfo parse_cpuinfo(const std::string& text);

/// This machine's CPU (Linux /proc/cpuinfo; "unknown" and no features elsewhere).
CpuInfo cpu_info();

}  // namespace sceneflow::core
