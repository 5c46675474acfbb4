// Gait evolution on the bundled pneumatic robot, on both engines
// (softlab-rigid, the default, and Bullet):
//   1. the step-size study behind each engine's default dt: drift of a robot
//      held statically actuated, and the travel of a rear-to-front wave gait
//      and its mirror, at dt = 0.25 to 5 ms (Bullet to 2 ms);
//   2. evaluations per second on 1 and 2 threads (same results) at each
//      engine's default step, the parallel efficiency, and the projected wall
//      time of a paper-scale run;
//   3. with --search: the GA against random search with the same number of
//      evaluations, over 5 seeds (population 40 x 10 generations).
// The paper-scale run itself is `time build/cli/softlab evolve -o RUN_DIR`;
// MuJoCo's model of the same robot is build/bench/lumped_peer.
// Run: build/bench/evolve_bench [--search]

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "softlab/core/parallel.h"
#include "softlab/evolve/evolution.h"
#include "softlab/evolve/gait_genome.h"
#include "softlab/sim/gait.h"
#include "softlab/sim/robot_world.h"

namespace {

using namespace softlab;

double Now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

Gait Wave(double period_s, bool forward) {
  Gait gait{period_s, {}, {}};
  for (int i = 0; i < 4; ++i) {
    const double on = 0.25 * (forward ? i : 3 - i);
    gait.on_fraction.push_back(on);
    gait.off_fraction.push_back(std::fmod(on + 0.25, 1.0));
  }
  return gait;
}

void StepStudy(const RobotModel& model) {
  std::printf("1. step size (dt)\n");
  std::printf("   engine         dt_ms  static_drift_mm  wave_fwd_mm_per_period  wave_back_mm_per_period"
              "  us_per_step\n");
  for (RobotEngine engine : {RobotEngine::kSoftlabRigid, RobotEngine::kBullet}) {
    for (double dt : {0.25e-3, 0.5e-3, 1e-3, 2e-3, 4e-3, 5e-3}) {
      if (engine == RobotEngine::kBullet && dt > 2.1e-3) continue;  // it creeps by millimetres from 1 ms on
      // Held actuation: all chambers on from 0.2 s; drift of the centre over the last 2 s.
      RobotWorld world(model, {dt, 10, engine});
      Eigen::Vector3d start = Eigen::Vector3d::Zero();
      const double t0 = Now();
      const int steps = static_cast<int>(std::lround(3.0 / dt));
      for (int s = 0; s < steps; ++s) {
        for (int a = 0; a < 4; ++a) world.SetActuator(a, world.time_s() >= 0.2 - 1e-12);
        if (s == static_cast<int>(std::lround(1.0 / dt))) start = world.CenterOfMass();
        world.Step();
      }
      const double us_per_step = (Now() - t0) / steps * 1e6;
      const double drift = (world.CenterOfMass() - start).head<2>().norm();
      GaitOptions options;
      options.model = engine;
      options.dt_s = dt;
      const GaitResult forward = EvaluateGait(model, Wave(1.2, true), options);
      const GaitResult backward = EvaluateGait(model, Wave(1.2, false), options);
      std::printf("   %-13s  %5.2f  %15.4f  %22.3f  %23.3f  %11.1f\n", RobotEngineName(engine), dt * 1e3, drift * 1e3,
                  forward.distance_per_period_m * 1e3, backward.distance_per_period_m * 1e3, us_per_step);
      std::fflush(stdout);
    }
  }
}

void Throughput(const RobotModel& model) {
  std::printf("2. throughput (each engine at its default step, periods drawn from 0.2-2 s)\n");
  const std::vector<GeneSpec> specs = GaitGeneSpecs(model, 0.2, 2.0);
  Random random(42);
  std::vector<std::vector<double>> genomes;
  for (int i = 0; i < 48; ++i) genomes.push_back(RandomGenome(specs, &random));
  for (RobotEngine engine : {RobotEngine::kSoftlabRigid, RobotEngine::kBullet}) {
    GaitOptions options;
    options.model = engine;
    options.dt_s = DefaultGaitStep(engine);
    std::printf("   %s, dt %.2f ms\n", RobotEngineName(engine), options.dt_s * 1e3);
    std::vector<double> rate(3, 0.0);
    std::vector<std::vector<double>> fitness(3, std::vector<double>(genomes.size()));
    for (int threads : {1, 2}) {
      const double t0 = Now();
      ParallelFor(static_cast<int>(genomes.size()), threads, [&](int i) {
        fitness[threads][i] = EvaluateGait(model, GenesToGait(model, genomes[i]), options).distance_per_period_m;
      });
      rate[threads] = genomes.size() / (Now() - t0);
      std::printf("   %d thread%s: %.2f evaluations/s\n", threads, threads > 1 ? "s" : "", rate[threads]);
    }
    std::printf("   identical fitness on 1 and 2 threads: %s\n", fitness[1] == fitness[2] ? "yes" : "NO");
    std::printf("   parallel efficiency on 2 threads: %.0f%%\n", 100 * rate[2] / (2 * rate[1]));
    const double evaluations = 200 + 149 * 190;  // elites are not re-evaluated
    std::printf("   projected paper-scale run (200 x 150, %.0f evaluations) on 2 threads: %.1f min\n", evaluations,
                evaluations / rate[2] / 60);
    std::fflush(stdout);
  }
}

void Search(const RobotModel& model) {
  std::printf("3. GA against random search, same evaluations (population 40 x 10 generations)\n");
  std::printf("   seed  ga_best_mm  random_best_mm  evaluations\n");
  const std::vector<GeneSpec> specs = GaitGeneSpecs(model, 0.2, 2.0);
  const Evaluator evaluate = GaitEvaluator(model, GaitOptions());
  const GenomeDescriber describe = [](const std::vector<double>& genes) { return Json{{"genes", genes}}; };
  int ga_wins = 0;
  for (int seed = 1; seed <= 5; ++seed) {
    EvolutionOptions options;
    options.ga.population = 40;
    options.ga.generations = 10;
    options.ga.elites = 4;
    options.ga.seed = seed;
    options.progress = false;
    options.run_dir = "/tmp/softlab_evolve_bench_" + std::to_string(seed) + "_" + std::to_string(std::lround(Now()));
    options.problem = {{"bench", "search"}};
    const EvolutionSummary ga = RunEvolution(specs, evaluate, describe, options);
    // Random search: as many uniform genomes as the GA evaluated.
    Random random(1000 + seed);
    std::vector<std::vector<double>> genomes;
    for (long i = 0; i < ga.evaluations; ++i) genomes.push_back(RandomGenome(specs, &random));
    std::vector<double> fitness(genomes.size(), -INFINITY);
    ParallelFor(static_cast<int>(genomes.size()), 0, [&](int i) {
      const Evaluation e = evaluate(genomes[i]);
      if (!e.failed) fitness[i] = e.fitness;
    });
    double best_random = -INFINITY;
    for (double f : fitness) best_random = std::max(best_random, f);
    ga_wins += ga.log.back().best > best_random ? 1 : 0;
    std::printf("   %4d  %10.3f  %14.3f  %11ld\n", seed, ga.log.back().best * 1e3, best_random * 1e3, ga.evaluations);
  }
  std::printf("   the GA found the better gait for %d of 5 seeds\n", ga_wins);
}

}  // namespace

int main(int argc, char** argv) {
  const RobotModel model = ReadRobotFile(std::string(SOFTLAB_SOURCE_DIR) + "/data/robots/pneumatic.json");
  StepStudy(model);
  Throughput(model);
  if (argc > 1 && std::strcmp(argv[1], "--search") == 0) Search(model);
  return 0;
}
