#pragma once
/// Long-running library functions report progress through a callback; the
/// CLI decides whether and how to show it.

#include <cstdint>
#include <functional>

namespace sceneflow::core {

/// Called with the number of finished work items and the total.
using ProgressCallback = std::function<void(std::int64_t done, std::int64_t total)>;

}  // namespace sceneflow::core
