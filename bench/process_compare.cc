// Whole processes, as a user scripting over a folder of files meets them:
//   1. start-up: `softlab --version`, `softlab --help` and every command's
//      --help (the goal: under 20 ms each);
//   2. `softlab mocap info` and `softlab mocap export` against py-c3d on the
//      same files in the same run: its reader reading every frame (what info
//      prints: bench/peers/py_c3d_info.py) and its own c3d2csv script; on the
//      held C3D files of ../shared/data/c3d and on a 100,000-frame file
//      written by softlab's C3D writer (the goal: at least 5x faster).
// Each time is the median wall time of RUNS runs of the whole process
// (spawned directly, output to /dev/null); the least is printed beside it.
// py-c3d is not a Debian package: point SOFTLAB_PY_C3D at a checkout of
// github.com/EmbodiedCognition/py-c3d; it runs on Debian's python3-numpy
// (SOFTLAB_PYTHON, default /usr/bin/python3). Without it, part 2 prints
// softlab's times alone and says why.
// Run: build/bench/process_compare [RUNS]

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

#include "common/shared_data.h"
#include "common/temp_folder.h"
#include "softlab/core/io.h"
#include "softlab/validate/mocap.h"

extern char** environ;

namespace {

using namespace softlab;

struct Timing {
  double median_s{NAN}, least_s{NAN};
  bool ok{false};
};

// Runs argv (argv[0] a path) `runs` times with `environment` added.
Timing Time(const std::vector<std::string>& argv, int runs, const std::vector<std::string>& environment = {}) {
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  std::vector<std::string> env_strings(environment);
  for (char** e = environ; *e != nullptr; ++e) env_strings.emplace_back(*e);
  std::vector<char*> env;
  for (const std::string& e : env_strings) env.push_back(const_cast<char*>(e.c_str()));
  env.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 2, "/dev/null", O_WRONLY, 0);
  std::vector<double> seconds;
  Timing timing;
  timing.ok = true;
  for (int r = 0; r < runs && timing.ok; ++r) {
    const auto start = std::chrono::steady_clock::now();
    pid_t pid = 0;
    int status = 1;
    timing.ok = posix_spawn(&pid, args[0], &actions, nullptr, args.data(), env.data()) == 0 &&
                waitpid(pid, &status, 0) == pid && WIFEXITED(status) && WEXITSTATUS(status) == 0;
    seconds.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  }
  posix_spawn_file_actions_destroy(&actions);
  if (!timing.ok) return timing;
  std::sort(seconds.begin(), seconds.end());
  timing.median_s = seconds[seconds.size() / 2];
  timing.least_s = seconds.front();
  return timing;
}

std::string Ms(const Timing& t) {
  if (!t.ok) return "failed";
  char text[64];
  std::snprintf(text, sizeof(text), "%.1f ms (least %.1f)", t.median_s * 1e3, t.least_s * 1e3);
  return text;
}

// The subcommands `softlab --help` lists.
std::vector<std::string> Commands() {
  std::vector<std::string> commands;
  FILE* pipe = popen((std::string(SOFTLAB_BIN) + " --help").c_str(), "r");
  std::string text;
  char buffer[4096];
  for (size_t n; (n = fread(buffer, 1, sizeof(buffer), pipe)) > 0;) text.append(buffer, n);
  pclose(pipe);
  std::istringstream lines(text.substr(text.find("Subcommands:") + 12));
  for (std::string line; std::getline(lines, line);) {
    std::istringstream words(line);
    std::string first;
    if (line.rfind("  ", 0) == 0 && line.size() > 2 && line[2] != ' ' && (words >> first)) commands.push_back(first);
  }
  return commands;
}

// 100,000 frames of 26 markers at 100 Hz, float data in millimetres, with gaps.
MocapData LargeLog() {
  MocapData data;
  data.rate_hz = 100;
  const int markers = 26, frames = 100000;
  for (int m = 0; m < markers; ++m) {
    data.labels.push_back("M" + std::to_string(m + 1));
    data.descriptions.emplace_back();
    data.units.push_back("mm");
  }
  for (int f = 0; f < frames; ++f) {
    const double t = f / data.rate_hz;
    for (int m = 0; m < markers; ++m) {
      const bool gap = (f / 37 + m) % 50 == 0;
      data.positions.push_back(gap ? Eigen::Vector3d::Constant(NAN)
                                   : Eigen::Vector3d(0.03 * m + 0.001 * t + 0.003 * std::sin(5.2 * t - m),
                                                     0.012 * std::cos(0.7 * t + m), 0.027 + 0.002 * std::sin(5.2 * t)));
      data.residuals_m.push_back(gap ? NAN : 0.0005);
    }
  }
  return data;
}

}  // namespace

int main(int argc, char** argv) {
  const int runs = argc > 1 ? std::max(1, std::atoi(argv[1])) : 11;
  const std::string softlab = SOFTLAB_BIN;

  std::printf("1. Start-up, median of %d whole processes\n\n| command | wall |\n|---|---|\n", runs);
  std::printf("| softlab --version | %s |\n", Ms(Time({softlab, "--version"}, runs)).c_str());
  std::printf("| softlab --help | %s |\n", Ms(Time({softlab, "--help"}, runs)).c_str());
  for (const std::string& command : Commands()) {
    std::printf("| softlab %s --help | %s |\n", command.c_str(), Ms(Time({softlab, command, "--help"}, runs)).c_str());
  }

  std::printf("\n2. softlab mocap against py-c3d, median of %d whole processes\n\n", runs);
  const std::string folder = testing::MakeTempFolder("process_compare");
  std::vector<std::string> files;
  const std::string held = testing::SharedDataDir("c3d");
  if (held.empty()) std::printf("../shared/data/c3d is absent: the held files are skipped\n");
  for (const char* name : {"Eb015pi.c3d", "Eb015vr.c3d", "Eb015sr.c3d", "basketball.c3d", "MyCube.c3d"}) {
    if (held.empty()) break;
    WriteFileAtomic(folder + "/" + name, ReadFileBytes(held + "/" + name));  // c3d2csv writes beside its input
    files.push_back(folder + "/" + name);
  }
  WriteC3d(LargeLog(), C3dWriteOptions(), folder + "/large_100000.c3d");
  files.push_back(folder + "/large_100000.c3d");

  const char* py_c3d = std::getenv("SOFTLAB_PY_C3D");
  const char* python_env = std::getenv("SOFTLAB_PYTHON");
  const std::string python = python_env != nullptr ? python_env : "/usr/bin/python3";
  const bool peer = py_c3d != nullptr && FileExists(std::string(py_c3d) + "/c3d/__init__.py") && FileExists(python);
  if (!peer) {
    std::printf("py-c3d: SOFTLAB_PY_C3D does not name a checkout of github.com/EmbodiedCognition/py-c3d (or %s is "
                "missing): softlab alone\n\n", python.c_str());
  }
  const std::vector<std::string> path = {"PYTHONPATH=" + std::string(py_c3d != nullptr ? py_c3d : "")};
  const std::string info_script = std::string(SOFTLAB_SOURCE_DIR) + "/bench/peers/py_c3d_info.py";
  std::printf("| file | size | frames x markers | info: softlab | info: py-c3d | ratio | export: softlab | "
              "export: py-c3d c3d2csv | ratio |\n|---|---|---|---|---|---|---|---|---|\n");
  for (const std::string& file : files) {
    const MocapData data = ReadC3d(file);
    const Timing info = Time({softlab, "mocap", "info", file}, runs);
    const Timing exported = Time({softlab, "mocap", "export", file, "-o", folder + "/out.csv"}, runs);
    Timing peer_info, peer_export;
    if (peer) {
      peer_info = Time({python, info_script, file}, runs, path);
      peer_export = Time({python, "-m", "c3d.scripts.c3d2csv", file}, runs, path);
    }
    auto ratio = [](const Timing& ours, const Timing& theirs) {
      char text[32];
      std::snprintf(text, sizeof(text), "%.1fx", theirs.median_s / ours.median_s);
      return ours.ok && theirs.ok ? std::string(text) : std::string("-");
    };
    std::printf("| %s | %.1f MB | %d x %d | %s | %s | %s | %s | %s | %s |\n", file.substr(file.rfind('/') + 1).c_str(),
                ReadFileBytes(file).size() / 1e6, data.num_frames(), data.num_markers(), Ms(info).c_str(),
                peer ? Ms(peer_info).c_str() : "-", ratio(info, peer_info).c_str(), Ms(exported).c_str(),
                peer ? Ms(peer_export).c_str() : "-", ratio(exported, peer_export).c_str());
    std::fflush(stdout);
  }
  return 0;
}
