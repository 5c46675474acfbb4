#pragma once
// Where the real-data files live for tests: ../shared/data beside the project
// (SOFTLAB_SOURCE_DIR is defined by tests/CMakeLists.txt). Tests that need them
// GTEST_SKIP() with a clear reason when the folder is absent.

#include <sys/stat.h>

#include <string>

namespace softlab::testing {

/// ../shared/data/<sub> if it exists, else "".
inline std::string SharedDataDir(const std::string& sub) {
  const std::string path = std::string(SOFTLAB_SOURCE_DIR) + "/../shared/data/" + sub;
  struct stat info;
  return stat(path.c_str(), &info) == 0 && S_ISDIR(info.st_mode) ? path : "";
}

}  // namespace softlab::testing
