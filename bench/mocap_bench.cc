// Motion-capture reading and validation speed:
//   1. C3D read speed (MB/s, frames/s) on the shared c3d.org files, parsing
//      from memory so the disk is not measured;
//   2. the comparison of a 10-trial table (6 markers, 60 s at 100 Hz each).
// No other C3D reader is packaged in Debian and this machine reaches no
// Python package index, so the comparison with a peer reader is not made here.
// Run: build/bench/mocap_bench

#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>

#include "common/shared_data.h"
#include "softlab/core/io.h"
#include "softlab/validate/compare.h"
#include "softlab/validate/mocap.h"

namespace {

using namespace softlab;

double Now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

MocapData Trial(double seconds, double lag_s, double noise_m, uint32_t seed) {
  MocapData data;
  data.rate_hz = 100;
  data.labels = {"M1", "M2", "M3", "M4", "M5", "M6"};
  std::mt19937 random(seed);
  std::normal_distribution<double> noise(0, noise_m);
  const int frames = static_cast<int>(seconds * 100);
  for (int f = 0; f < frames; ++f) {
    const double t = f / 100.0 - lag_s;
    for (int m = 0; m < 6; ++m) {
      data.positions.push_back(Eigen::Vector3d(0.03 * m + 0.01 * t + 0.003 * std::sin(5.2 * t - m) + noise(random),
                                               (m % 2 ? 0.012 : -0.012) + noise(random),
                                               0.027 + 0.002 * std::sin(5.2 * t + m) + noise(random)));
    }
  }
  return data;
}

}  // namespace

int main() {
  std::printf("1. C3D read speed (from memory)\n");
  const std::string folder = testing::SharedDataDir("c3d");
  if (folder.empty()) {
    std::printf("   ../shared/data/c3d is absent: skipped\n");
  } else {
    for (const char* name : {"Eb015pi.c3d", "Eb015vr.c3d", "Eb015sr.c3d", "basketball.c3d"}) {
      const std::string bytes = ReadFileBytes(folder + "/" + name);
      const int repeats = 200;
      int frames = 0;
      const double t0 = Now();
      for (int i = 0; i < repeats; ++i) frames += ParseC3d(bytes, name).num_frames();
      const double seconds = Now() - t0;
      std::printf("   %-15s %7.1f KB  %8.1f MB/s  %10.0f frames/s\n", name, bytes.size() / 1024.0,
                  bytes.size() * repeats / seconds / 1e6, frames / seconds);
    }
  }
  std::printf("2. validate: 10 trials of 6 markers, 60 s at 100 Hz\n");
  const double t0 = Now();
  double ratio = 0;
  for (int i = 0; i < 10; ++i) {
    CompareOptions options;
    options.period_s = 1.2;
    ratio += CompareTrajectories(Trial(60, 0.3, 5e-4, i), Trial(60, 0, 0, 100 + i), options).distance_ratio;
  }
  std::printf("   %.2f s for the table (mean distance ratio %.3f)\n", Now() - t0, ratio / 10);
  return 0;
}
