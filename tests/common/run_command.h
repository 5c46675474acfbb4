#pragma once
// Running a shell command from a test: its exit code and its output.

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <string>

namespace softlab::testing {

struct Outcome {
  int exit_code;
  std::string out;  // stdout and stderr together
};

/// Runs `command` with sh, stderr merged into stdout.
inline Outcome RunCommand(const std::string& command) {
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  std::string out;
  std::array<char, 4096> buffer;
  size_t n = 0;
  while ((n = fread(buffer.data(), 1, buffer.size(), pipe)) > 0) out.append(buffer.data(), n);
  const int status = pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

}  // namespace softlab::testing
