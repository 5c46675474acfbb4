#pragma once
// The contract every reader's fuzz target checks (tests/fuzz/*_fuzz.cc): on
// any bytes, a reader either returns a value that passes the target's checks
// or throws InputError with one line that starts with the input's name.
// Anything else (another exception, a crash, a sanitizer report, a hang, a
// huge allocation) is a bug. The same targets run under libFuzzer
// (SOFTLAB_FUZZ) and, through replay_main.cc, over the kept inputs in every
// build.

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "softlab/core/error.h"

namespace softlab::fuzz {

/// Whether the last input was read without an error (the replay driver's
/// --valid check: seed inputs must read).
inline bool last_input_read = false;
inline std::string last_error;  // the last input's InputError message, if any

inline std::string Bytes(const uint8_t* data, size_t size) {
  return std::string(reinterpret_cast<const char*>(data), size);
}

[[noreturn]] inline void Violation(const std::string& what) {
  std::fprintf(stderr, "fuzz contract violated: %s\n", what.c_str());
  std::fflush(stderr);
  std::abort();
}

/// Aborts with `what` unless `ok`: a check on a value a reader returned.
inline void Check(bool ok, const std::string& what) {
  if (!ok) Violation(what);
}

/// Runs `read`; an InputError must be one line starting with `origin`.
/// Returns (and keeps in last_input_read) whether `read` returned.
template <typename Read>
bool Run(const std::string& origin, Read&& read) {
  last_input_read = false;
  last_error.clear();
  try {
    read();
    last_input_read = true;
  } catch (const InputError& e) {
    const std::string what = e.what();
    last_error = what;
    if (what.rfind(origin, 0) != 0) Violation("the error does not start with '" + origin + "': " + what);
    if (what.find('\n') != std::string::npos) Violation("the error is not one line: " + what);
  }
  return last_input_read;
}

}  // namespace softlab::fuzz

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size);
