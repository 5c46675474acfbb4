#pragma once
// Test files: a fresh folder under /tmp, and reading a file back whole.

#include <stdlib.h>

#include <fstream>
#include <sstream>
#include <string>

namespace softlab::testing {

/// Creates /tmp/softlab_<tag>_XXXXXX and returns its path.
inline std::string MakeTempFolder(const std::string& tag) {
  std::string pattern = "/tmp/softlab_" + tag + "_XXXXXX";
  const char* folder = mkdtemp(pattern.data());
  return folder != nullptr ? std::string(folder) : std::string();
}

/// The bytes of `path` ("" if it cannot be read).
inline std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

}  // namespace softlab::testing
