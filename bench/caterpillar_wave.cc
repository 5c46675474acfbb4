// The soft caterpillar (data/robots/caterpillar.json) driven by the hand-made
// peristaltic wave (sim/peristaltic_wave.h, 0.5 s per gap) instead of an
// evolved controller, on each body. Prints, for
// each body, the leading edge's travel, the centre of mass's, the mean
// contraction of a heated gap and that estimate. `ramp` overrides the
// robot's sma.ramp (the share of the contraction over which a wire's pull
// rises): Bullet's fem body resolves a wire within its one Newton step at
// 0.5, not at the bundled 0.05.
// `step-study` runs softlab-fem at 5, 2.5 and 1 ms, each `runs` times with
// the friction coefficient changed by 1e-9 x the run's number, and prints the
// mean and spread of the travels: a crawl is a sequence of stick and slip
// decisions, and with the active-set friction softlab-fem had before, a
// change far below any physical meaning moved a single run's travel by
// several percent; the step is judged by whether the means differ by more
// than the spread.
// Run: build/bench/caterpillar_wave [softlab-fem|fem|pbd|all] [seconds] [dt_s] [ramp] [--robot FILE]
//        [--tolerance X]
//      build/bench/caterpillar_wave step-study [seconds] [runs] [--robot FILE]
// --robot runs another soft-robot file of the caterpillar's layout (the same
// caterpillar meshed finer, for the convergence in the mesh); --tolerance sets
// softlab-fem's solver tolerance (the study of what it buys).

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <future>
#include <string>
#include <vector>

#include "softlab/sim/peristaltic_wave.h"
#include "softlab/sim/soft_robot.h"
#include "softlab/sim/soft_world.h"

namespace {

using namespace softlab;

// direction +1: gap1 (tail) to gap4 (head); -1: head to tail.
PeristalticWaveResult RunWave(const SoftRobotModel& model, const SoftSimOptions& options, int direction,
                              double phase_s, double seconds) {
  PeristalticWaveOptions wave;
  wave.tail_to_head = direction > 0;
  wave.phase_s = phase_s;
  wave.seconds = seconds;
  return RunPeristalticWave(model, options, wave);
}

// A softlab-fem solver total per step (0 on the other bodies).
double PerStep(const PeristalticWaveResult& r, long total) {
  return static_cast<double>(total) / static_cast<double>(std::max(1L, r.solver.steps));
}

struct Spread {
  double mean{0}, sd{0}, low{0}, high{0};
};

Spread Summarize(const std::vector<double>& v) {
  Spread s;
  s.low = *std::min_element(v.begin(), v.end());
  s.high = *std::max_element(v.begin(), v.end());
  for (double x : v) s.mean += x / v.size();
  for (double x : v) s.sd += (x - s.mean) * (x - s.mean) / std::max<size_t>(1, v.size() - 1);
  s.sd = std::sqrt(s.sd);
  return s;
}

// softlab-fem's travels at three steps, `runs` perturbed runs each (two at
// a time; each run is deterministic, so the table is too).
int StepStudy(const SoftRobotModel& model, double phase_s, double seconds, int runs) {
  std::printf("softlab-fem, %d runs per step, friction x (1 + 1e-9 k), k = 0..%d; mm, mean +/- sd [min, max]\n", runs,
              runs - 1);
  std::printf("%-8s %-13s %34s %34s %9s\n", "step", "wave", "edge", "com", "wall (s)");
  for (double dt_s : {0.005, 0.0025, 0.001}) {
    for (int direction : {+1, -1}) {
      std::vector<double> edge(runs), com(runs);
      const auto start = std::chrono::steady_clock::now();
      for (int k = 0; k < runs; k += 2) {
        std::vector<std::future<PeristalticWaveResult>> pending;
        for (int j = k; j < std::min(runs, k + 2); ++j) {
          pending.push_back(std::async(std::launch::async, [&, j] {
            SoftRobotModel perturbed = model;
            perturbed.friction *= 1.0 + 1e-9 * j;
            SoftSimOptions options;
            options.body = SoftBodyKind::kSoftlabFem;
            options.dt_s = dt_s;
            return RunWave(perturbed, options, direction, phase_s, seconds);
          }));
        }
        for (size_t j = 0; j < pending.size(); ++j) {
          const PeristalticWaveResult r = pending[j].get();
          if (!r.failure.empty()) std::printf("run %d: %s\n", k + static_cast<int>(j), r.failure.c_str());
          edge[k + j] = r.travel_m * 1e3;
          com[k + j] = r.com_travel_m * 1e3;
        }
      }
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      const Spread e = Summarize(edge), c = Summarize(com);
      std::printf("%5.1f ms %-13s %7.3f +/- %5.3f [%6.3f, %6.3f] %7.3f +/- %5.3f [%6.3f, %6.3f] %9.1f\n", dt_s * 1e3,
                  direction > 0 ? "tail to head" : "head to tail", e.mean, e.sd, e.low, e.high, c.mean, c.sd, c.low,
                  c.high, wall);
      std::fflush(stdout);
    }
  }
  return 0;
}

// Removes `flag` and its value from the arguments; the value, or `fallback`.
std::string TakeFlag(int* argc, char** argv, const std::string& flag, const std::string& fallback) {
  for (int k = 1; k + 1 < *argc; ++k) {
    if (std::string(argv[k]) != flag) continue;
    const std::string value = argv[k + 1];
    for (int j = k; j + 2 < *argc; ++j) argv[j] = argv[j + 2];
    *argc -= 2;
    return value;
  }
  return fallback;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string robot =
      TakeFlag(&argc, argv, "--robot", std::string(SOFTLAB_SOURCE_DIR) + "/data/robots/caterpillar.json");
  const double tolerance = std::atof(TakeFlag(&argc, argv, "--tolerance", "0").c_str());  // 0: the default
  const std::string which = argc > 1 ? argv[1] : "all";
  const double seconds = argc > 2 ? std::atof(argv[2]) : 10.0;
  const double dt_s = argc > 3 ? std::atof(argv[3]) : 0.0;  // 0: each body's default
  const double phase_s = 0.5;
  SoftRobotModel model;
  try {
    model = ReadSoftRobotFile(robot);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "caterpillar_wave: %s\n", e.what());
    return 1;
  }
  if (which == "step-study") return StepStudy(model, phase_s, seconds, argc > 3 ? std::max(2, std::atoi(argv[3])) : 6);
  if (argc > 4) model.sma.ramp = std::atof(argv[4]);
  if (std::string why; !model.sma.IsValid(&why)) {
    std::fprintf(stderr, "caterpillar_wave: %s\n", why.c_str());
    return 1;
  }
  std::printf("peristaltic wave, %.1f s per gap, %.0f s, friction %.1f, wire force limit %.2f N, ramp %.2f\n", phase_s,
              seconds, model.friction, model.sma.max_force_n, model.sma.ramp);
  std::printf("%-11s %-13s %6s %12s %11s %15s %14s %8s %9s %10s %10s\n", "body", "wave", "waves", "edge (mm)",
              "com (mm)", "contraction", "estimate (mm)", "wall (s)", "it/step", "rows/step", "facts/step");
  for (SoftBodyKind body : {SoftBodyKind::kSoftlabFem, SoftBodyKind::kFem, SoftBodyKind::kPbd}) {
    if (which != "all" && which != SoftBodyKindName(body)) continue;
    SoftSimOptions options;
    options.body = body;
    if (dt_s > 0) options.dt_s = dt_s;
    if (tolerance > 0) options.softlab_fem_tolerance = tolerance;
    for (int direction : {+1, -1}) {
      const PeristalticWaveResult r = RunWave(model, options, direction, phase_s, seconds);
      // Each finished wave moves the body by one gap contraction, forward for
      // a tail-to-head wave.
      std::printf("%-11s %-13s %6d %12.3f %11.3f %12.3f mm %14.3f %8.1f %9.1f %10.1f %10.3f %s\n",
                  SoftBodyKindName(body), direction > 0 ? "tail to head" : "head to tail", r.waves, r.travel_m * 1e3,
                  r.com_travel_m * 1e3, r.contraction_m * 1e3, direction * r.waves * r.contraction_m * 1e3, r.wall_s,
                  PerStep(r, r.solver.iterations), PerStep(r, r.solver.factor_updates),
                  PerStep(r, r.solver.refactorizations), r.failure.c_str());
    }
  }
  // Whether the position-based body's travel is converged in its solver
  // iterations (the material's pbd block was calibrated at 64).
  if (which != "all" && which != "pbd") return 0;
  std::printf("\npbd, tail-to-head wave, by position-solver iterations:\n");
  for (int iterations : {64, 32, 16, 8}) {
    SoftSimOptions options;
    options.pbd_iterations = iterations;
    const PeristalticWaveResult r = RunWave(model, options, +1, phase_s, seconds);
    std::printf("  %2d iterations: edge %7.3f mm, com %7.3f mm, contraction %.3f mm %s\n", iterations,
                r.travel_m * 1e3, r.com_travel_m * 1e3, r.contraction_m * 1e3, r.failure.c_str());
  }
}
