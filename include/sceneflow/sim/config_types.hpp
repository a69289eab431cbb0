#pragma once
/// Value types shared by the simulator's configs.

#include <cstdint>

namespace sceneflow::sim {

/// A closed interval [lo, hi] of reals from which a scene draws uniformly.
/// JSON: [lo, hi] or a single number (lo = hi).
struct Range {
  double lo = 0.0;
  double hi = 0.0;
};

/// A closed interval [lo, hi] of counts from which a scene draws uniformly.
/// JSON: [lo, hi] or a single integer.
struct CountRange {
  std::int64_t lo = 0;
  std::int64_t hi = 0;
};

}  // namespace sceneflow::sim
