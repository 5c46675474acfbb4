#pragma once
// The message of the InputError a call throws.

#include <functional>
#include <string>

#include "softlab/core/error.h"

namespace softlab::testing {

/// What `call` throws as InputError, or "" when it returns.
inline std::string InputErrorOf(const std::function<void()>& call) {
  try {
    call();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace softlab::testing
