#pragma once

// The one-line message of the c10::Error (TORCH_CHECK) thrown by f, or "<no error>" when f does not throw.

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

}  // namespace sceneflow::test
