#include "sceneflow/core/parallel.hpp"

#include <exception>

namespace sceneflow::core {

void run_both(const std::function<void()>& first, const std::function<void()>& second) {
  // An exception must not leave an OpenMP section: each is caught there and the first rethrown here.
  std::exception_ptr failure;
  const auto guarded = [&failure](const std::function<void()>& stage) {
    try {
      stage();
    } catch (...) {
#pragma omp critical(sceneflow_run_both_failure)
      if (!failure) failure = std::current_exception();
    }
  };
#pragma omp parallel sections
  {
#pragma omp section
    guarded(first);
#pragma omp section
    guarded(second);
  }
  if (failure) std::rethrow_exception(failure);
}

}  // namespace sceneflow::core
