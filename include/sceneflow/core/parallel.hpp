#pragma once
/// Two independent stages at once: e.g. the ground removal of both frames of a pair, or a sweep's clustering
/// beside its registration in the stream.

#include <functional>

namespace sceneflow::core {

/// Runs `first` and `second`, each on a thread of its own where OpenMP may use two (in turn, first then second,
/// where it may use one), and rethrows the exception of the first to throw once both have ended. Stages given
/// here run their own parallel loops on one thread, so give it only stages that do not need the others' cores.
void run_both(const std::function<void()>& first, const std::function<void()>& second);

}  // namespace sceneflow::core
