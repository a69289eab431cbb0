// The options' checks, apart from the loss itself: they need no tensor code, so that the config readers (and their
// fuzz target) can use them without LibTorch's operators.

#include <cmath>
#include <string>

#include "sceneflow/core/error.hpp"
#include "sceneflow/losses/self_supervised_loss.hpp"

namespace sceneflow::losses {
namespace {

void check_weight(double value, const std::string& key) {
  if (!std::isfinite(value) || value < 0) {
    throw core::ConfigError(key, "must be a finite number >= 0, got " + std::to_string(value));
  }
}

}  // namespace

void SelfSupervisedLossOptions::validate(const std::string& prefix) const {
  check_weight(w_nn, prefix + ".w_nn");
  check_weight(w_cycle, prefix + ".w_cycle");
  if (!std::isfinite(lambda) || lambda < 0 || lambda > 1) {
    throw core::ConfigError(prefix + ".lambda", "must lie in [0,1], got " + std::to_string(lambda));
  }
  if (w_nn == 0 && w_cycle == 0) {
    throw core::ConfigError(prefix + ".w_nn", "w_nn and w_cycle are both 0: nothing to train");
  }
}

}  // namespace sceneflow::losses
