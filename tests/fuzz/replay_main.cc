// Runs a fuzz target's LLVMFuzzerTestOneInput over kept inputs, without
// libFuzzer: the regression test of every build (ctest fuzz_replay_*).
//   <target>_replay [--valid] PATH...   PATH: a file or a folder of files
// --valid: every input must also read without an error (the seed corpora).
// Exit code 0 when all inputs keep the contract; a violation aborts.

#include <dirent.h>
#include <sys/stat.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "fuzz_target.h"

namespace {

std::vector<std::string> InputsIn(const std::string& path) {
  struct stat info {};
  if (stat(path.c_str(), &info) != 0) {
    std::fprintf(stderr, "%s: no such file or folder\n", path.c_str());
    std::exit(1);
  }
  if (!S_ISDIR(info.st_mode)) return {path};
  std::vector<std::string> files;
  if (DIR* dir = opendir(path.c_str())) {
    while (const dirent* entry = readdir(dir)) {
      const std::string name = entry->d_name;
      if (name[0] != '.') files.push_back(path + "/" + name);
    }
    closedir(dir);
  }
  std::sort(files.begin(), files.end());
  return files;
}

}  // namespace

int main(int argc, char** argv) {
  bool valid = false;
  std::vector<std::string> inputs;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--valid") {
      valid = true;
      continue;
    }
    for (const std::string& file : InputsIn(arg)) inputs.push_back(file);
  }
  size_t failures = 0;
  for (const std::string& file : inputs) {
    std::ifstream in(file, std::ios::binary);
    std::stringstream bytes;
    bytes << in.rdbuf();
    const std::string data = bytes.str();
    LLVMFuzzerTestOneInput(reinterpret_cast<const uint8_t*>(data.data()), data.size());
    if (valid && !softlab::fuzz::last_input_read) {
      std::fprintf(stderr, "%s: a seed input does not read: %s\n", file.c_str(), softlab::fuzz::last_error.c_str());
      ++failures;
    }
  }
  std::printf("%zu inputs kept the contract", inputs.size());
  if (valid) std::printf("; %zu of them read", inputs.size() - failures);
  std::printf("\n");
  return failures == 0 ? 0 : 1;
}
