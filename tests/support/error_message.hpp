#pragma once

// The one-line message of the c10::Error (TORCH_CHECK) thrown by f, or "<no error>" when f does not throw; and
// what() of an exception of another type.

#include <c10/util/Exception.h>

#include <string>

namespace sceneflow::test {

template <class F>
std::string error_message(F&& f) {
  try {
    f();
  } catch (const c10::Error& e) {
    return e.what_without_backtrace();
  }
  return "<no error>";
}

/// what() of the E thrown by f (e.g. core::ConfigError), or "<no error>"; other exceptions pass through.
template <class E, class F>
std::string message_of(F&& f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  }
  return "<no error>";
}

}  // namespace sceneflow::test
