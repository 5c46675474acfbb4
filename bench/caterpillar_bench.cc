// The soft caterpillar (data/robots/caterpillar.json):
//   1. size of the bundled mesh and of a finer one meshed here (CGAL, 4 mm);
//   2. simulation steps per second of the position-based body at the
//      material's 64 solver iterations and at fewer, of Bullet's FEM body
//      and of softlab's;
//   3. evaluations (the default 1500 steps) per second on 1 and 2 threads, and the
//      projected wall time of a paper-scale evolution (200 x 150, 10 elites);
//      what random controllers do: the travel of the centre of mass and of
//      the leading edge, with the weights alone and with thresholds evolved;
//      the hand-wired relay controllers against the hand-made wave;
//   4. resolution: a short evolution on the bundled mesh, its final
//      population re-scored on the finer mesh, and the rank correlation.
// Run: build/bench/caterpillar_bench [softlab-fem|pbd|fem] (the body of 3 and 4)

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <string>
#include <vector>

#include "softlab/core/io.h"
#include "softlab/core/parallel.h"
#include "softlab/evolve/evolution.h"
#include "softlab/core/random.h"
#include "softlab/evolve/soft_gait.h"
#include "softlab/meshing/tet_io.h"
#include "softlab/meshing/tet_mesher.h"
#include "softlab/sim/peristaltic_wave.h"
#include "softlab/validate/compare.h"

namespace {

using namespace softlab;

double Now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

double StepsPerSecond(const SoftRobotModel& model, const SoftSimOptions& options, int steps) {
  SoftRobotWorld world(model, options);
  const double start = Now();
  for (int s = 0; s < steps; ++s) {
    world.SetMuscle(s / 50 % static_cast<int>(model.muscles.size()), (s / 25) % 2 == 0);
    world.Step();
  }
  return steps / (Now() - start);
}

}  // namespace

int main(int argc, char** argv) {
  const SoftBodyKind body = ParseSoftBodyKind(argc > 1 ? argv[1] : "softlab-fem");
  const std::string robot = std::string(SOFTLAB_SOURCE_DIR) + "/data/robots/caterpillar.json";
  const SoftRobotModel coarse = ReadSoftRobotFile(robot);

  // 1. A finer mesh of the same surface, and a robot file that uses it.
  const std::string folder = "/tmp/softlab_caterpillar_bench";
  MakeDirectories(folder);
  MeshingOptions meshing;
  meshing.size_m = 0.004;
  WriteTetMesh(MeshSurface(MakeCaterpillarSurface(CaterpillarShape()), meshing), folder + "/fine.vtk");
  Json fine_json = ParseJsonText(ReadFileBytes(robot), robot);
  fine_json["mesh"] = folder + "/fine.vtk";
  WriteFileAtomic(folder + "/fine.json", fine_json.dump(2));
  const SoftRobotModel fine = ReadSoftRobotFile(folder + "/fine.json");
  for (const SoftRobotModel* m : {&coarse, &fine}) {
    std::printf("mesh %s: %d nodes, %ld tets, %.1f g\n", m == &coarse ? "bundled (8 mm)" : "fine (4 mm)",
                m->num_nodes(), static_cast<long>(m->mesh.T.rows()), m->total_mass_kg() * 1e3);
  }

  // 2. Steps per second.
  std::printf("\nsteps per second (1 thread):\n");
  for (int iterations : {64, 16, 4}) {
    SoftSimOptions o;
    o.pbd_iterations = iterations;
    std::printf("  pbd, %2d iterations, dt %.0f ms: %8.0f (bundled)  %8.0f (fine)\n", iterations,
                SoftStep(coarse, o) * 1e3, StepsPerSecond(coarse, o, 600), StepsPerSecond(fine, o, 600));
  }
  SoftSimOptions fem;
  fem.body = SoftBodyKind::kFem;
  const double fem_rate = StepsPerSecond(coarse, fem, 100);
  std::printf("  fem, dt %.0f ms: %8.1f (bundled)\n", SoftStep(coarse, fem) * 1e3, fem_rate);
  // softlab-fem at its default step (10 ms) and at 5 ms.
  for (double dt_s : {0.0, 0.005}) {
    SoftSimOptions own;
    own.body = SoftBodyKind::kSoftlabFem;
    own.dt_s = dt_s;
    const double own_rate = StepsPerSecond(coarse, own, 600), own_fine = StepsPerSecond(fine, own, 300);
    std::printf("  softlab-fem, dt %.0f ms: %8.1f (bundled)  %8.1f (fine)\n", SoftStep(coarse, own) * 1e3, own_rate,
                own_fine);
    std::printf("  simulated seconds per wall second: softlab-fem %.3f, fem %.3f (%.1fx)\n",
                own_rate * SoftStep(coarse, own), fem_rate * SoftStep(coarse, fem),
                own_rate * SoftStep(coarse, own) / (fem_rate * SoftStep(coarse, fem)));
  }

  // 3. Evaluations per second: the same 8 random genomes on 1 and 2 threads.
  const SnnOptions snn = ModelSnnOptions(coarse);
  const std::vector<GeneSpec> specs = SnnGeneSpecs(coarse, snn);
  SoftGaitOptions scoring;
  scoring.sim.body = body;
  std::printf("\nevaluations and resolution on %s\n", SoftBodyKindName(body));
  Random random(7);
  std::vector<std::vector<double>> genomes(8);
  for (auto& genes : genomes) genes = RandomGenome(specs, &random);
  double rate[3] = {0, 0, 0};
  std::vector<double> fitness[3];
  for (int threads : {1, 2}) {
    fitness[threads].assign(genomes.size(), 0.0);
    const double start = Now();
    ParallelFor(static_cast<int>(genomes.size()), threads, [&](int i) {
      fitness[threads][i] = EvaluateSoftGait(coarse, snn, genomes[i], scoring).fitness_m;
    });
    rate[threads] = genomes.size() / (Now() - start);
  }
  const long paper = 200 + 149L * (200 - 10);
  std::printf("\nevaluations (%d steps) per second: %.3f on 1 thread, %.3f on 2 (efficiency %.0f%%, results %s)\n",
              scoring.steps, rate[1], rate[2], 100 * rate[2] / (2 * rate[1]),
              fitness[1] == fitness[2] ? "identical" : "DIFFERENT");
  // Each generation after the first scores all but its elites again (10 of 60 for the lab run).
  const long lab = 60 + 24L * (60 - 10);
  std::printf("paper-scale evolution (200 x 150, %ld evaluations) projected: %.1f h on 2 threads (goal on "
              "softlab-fem: 30 h), %.1f h on 64 cores at the 1-thread rate (evolve --mpi)\n",
              paper, paper / rate[2] / 3600, paper / (64 * rate[1]) / 3600);
  std::printf("lab-scale evolution (60 x 25, %ld evaluations) projected: %.0f min on 2 threads (goal: 90 min)\n", lab,
              lab / rate[2] / 60);
  // The same 8 and 8 more from the --evolve-thresholds ranges: the travel
  // of the centre of mass and of the leading edge, which a body that stays
  // shorter takes back.
  SnnOptions thresholds = snn;
  thresholds.evolve_thresholds = true;
  for (const SnnOptions* controller : std::vector<const SnnOptions*>{&snn, &thresholds}) {
    std::vector<std::vector<double>> drawn = genomes;
    if (controller == &thresholds) {
      for (auto& genes : drawn) genes = RandomGenome(SnnGeneSpecs(coarse, *controller), &random);
    }
    std::vector<SoftGaitResult> results(drawn.size());
    ParallelFor(static_cast<int>(drawn.size()), 2,
                [&](int i) { results[i] = EvaluateSoftGait(coarse, *controller, drawn[i], scoring); });
    std::printf("random controllers%s (travel in %d steps, mm):\n  centre of mass:", controller == &snn ? "" :
                " with thresholds", scoring.steps);
    for (const SoftGaitResult& r : results) std::printf(" %+7.3f", r.com_travel_m * 1e3);
    std::printf("\n  leading edge:  ");
    for (const SoftGaitResult& r : results) std::printf(" %+7.3f", r.travel_m * 1e3);
    std::printf("\n  muscles switching (on for part of the run):");
    for (const SoftGaitResult& r : results) {
      std::printf(" %d", static_cast<int>(std::count_if(r.on_fraction.begin(), r.on_fraction.end(),
                                                         [](double on) { return on > 0 && on < 1; })));
    }
    std::printf("\n");
  }

  // What the controller can express: the hand-wired relays, against the
  // hand-made tail-to-head wave over the same time.
  PeristalticWaveOptions wave;
  wave.settle_s = scoring.settle_s;
  wave.seconds = scoring.steps * SoftStep(coarse, scoring.sim);
  const PeristalticWaveResult by_hand = RunPeristalticWave(coarse, scoring.sim, wave);
  std::printf("\nhand-wired relay controllers, %.0f s (centre of mass / leading edge, mm):\n", wave.seconds);
  for (bool head_first : {true, false}) {
    const HandWiredController relay = RelayController(coarse, head_first);
    const SoftGaitResult r = EvaluateSoftGait(coarse, relay.options, relay.genes, scoring);
    std::printf("  starting at the %s: %+7.3f / %+7.3f %s\n", head_first ? "head" : "tail", r.com_travel_m * 1e3,
                r.travel_m * 1e3, r.failure.c_str());
  }
  std::printf("  hand-made wave, tail to head: %+7.3f / %+7.3f %s\n", by_hand.com_travel_m * 1e3,
              by_hand.travel_m * 1e3, by_hand.failure.c_str());

  // 4. Resolution: a short evolution on the bundled mesh, its final
  // population scored again on the fine mesh.
  EvolutionOptions evolution;
  evolution.ga.population = 10;
  evolution.ga.generations = 3;
  evolution.ga.elites = 2;
  evolution.ga.seed = 3;
  evolution.threads = 2;
  evolution.progress = false;
  evolution.run_dir = folder + "/run";
  std::system(("rm -rf " + evolution.run_dir).c_str());
  evolution.problem = {{"robot", coarse.name}};
  const EvolutionSummary summary = RunEvolution(
      specs, SoftGaitEvaluator(coarse, snn, scoring),
      [&](const std::vector<double>& genes) { return SoftGenomeJson(coarse, "", snn, scoring, genes); }, evolution);
  std::vector<double> on_coarse, on_fine(summary.population.size());
  for (const Individual& individual : summary.population) on_coarse.push_back(individual.fitness);
  ParallelFor(static_cast<int>(summary.population.size()), 2, [&](int i) {
    on_fine[i] = EvaluateSoftGait(fine, snn, summary.population[i].genes, scoring).fitness_m;
  });
  std::printf("\nfinal population of a 10 x 3 evolution on the bundled mesh (travel, mm):\n  bundled:");
  for (double f : on_coarse) std::printf(" %6.2f", f * 1e3);
  std::printf("\n  fine:   ");
  for (double f : on_fine) std::printf(" %6.2f", f * 1e3);
  std::printf("\n  Spearman rank correlation: %.2f\n", RankCorrelation(on_coarse, on_fine));
  return 0;
}
