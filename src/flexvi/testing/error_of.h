// The message of the flexvi::Error that `f` throws, or "(no error)" (tests only; header only).
#pragma once

#include <functional>
#include <string>

#include "flexvi/core/error.h"

namespace flexvi::testing {

inline std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace flexvi::testing
