// softlab evolve: the paper's genetic algorithm on a lumped robot's open-loop gait or a soft robot's
// spiking controllers.

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <csignal>
#include <iostream>
#include <memory>

#include "commands.h"
#include "list_flags.h"
#include "robot_flags.h"
#include "softlab/core/error.h"
#include "softlab/core/io.h"
#include "softlab/core/parallel.h"
#include "softlab/core/units.h"
#include "softlab/evolve/evolution.h"
#include "softlab/evolve/gait_genome.h"
#include "softlab/evolve/mpi_pool.h"
#include "softlab/evolve/soft_gait.h"
#include "softlab/validate/compare.h"

#ifndef SOFTLAB_VERSION
#define SOFTLAB_VERSION "unknown"
#endif

namespace softlab {
namespace {

// Ctrl-C (SIGINT) or SIGTERM: the first asks the run to stop after the
// generation in progress has been checkpointed; a second stops at once (the
// previous checkpoint is whole: every file is replaced atomically).
std::atomic<bool> g_stop{false};

void OnStopSignal(int signal) {
  if (g_stop.exchange(true)) {
    std::signal(signal, SIG_DFL);
    std::raise(signal);
    return;
  }
  static const char kMessage[] =
      "\nevolve: stopping after this generation's checkpoint (again to stop at once)\n";
  const ssize_t ignored = write(STDERR_FILENO, kMessage, sizeof(kMessage) - 1);
  (void)ignored;
}

// Restores the previous handlers when the command returns.
class StopSignals {
 public:
  StopSignals() {
    g_stop = false;
    previous_int_ = std::signal(SIGINT, OnStopSignal);
    previous_term_ = std::signal(SIGTERM, OnStopSignal);
  }
  ~StopSignals() {
    std::signal(SIGINT, previous_int_);
    std::signal(SIGTERM, previous_term_);
  }

 private:
  void (*previous_int_)(int);
  void (*previous_term_)(int);
};

// A fitness the GA reports must be the robot's, not the step's. By default
// (--step-check elites) every genome that reaches the elites is scored again
// at half the step and keeps the lower of its two scores; with best, only the
// best genome is scored again, at the end of the run. Either way its two
// scores are printed, and a change of more than kStepTolerance is a warning.
enum class StepCheckMode { kElites, kBest, kNone };

StepCheckMode ParseStepCheck(const std::string& name) {
  if (name == "elites") return StepCheckMode::kElites;
  if (name == "best") return StepCheckMode::kBest;
  if (name == "none") return StepCheckMode::kNone;
  throw InputError("--step-check: expected elites, best or none, not '" + name + "'");
}

void StepCheck(const Individual& best, const Evaluator& halved, double step_s, const std::string& unit) {
  const double scored = best.rescored ? best.fitness_scored : best.fitness;
  double again = best.fitness_rescored;
  if (!best.rescored) {
    const Evaluation result = halved(best.genes);
    if (result.failed) {
      std::cerr << "softlab: warning: the best genome blows up at half the step (" << FormatNumber(step_s * 0.5e3)
                << " ms): " << result.failure << "\n";
      return;
    }
    again = result.fitness;
  }
  std::cout << "evolve: step check: the best scores " << StepCheckText(scored, again, step_s, unit)
            << (best.rescored ? "; its fitness is the lower" : "") << "\n";
  if (!(std::abs(StepChange(scored, again)) <= kStepTolerance)) {
    std::cerr << "softlab: warning: halving the step changes the best genome's fitness by more than "
              << FormatNumber(100 * kStepTolerance) << "%: it is not converged in the step; re-score the hall of "
              << "fame with softlab replay --check-step, or evolve at a smaller --dt\n";
  }
}

// A run on the reduced body: its hall of fame scored again on softlab-fem
// (the same steps, controller and fitness), in rescored.csv, with the rank
// correlation of the two scores and the best gaits' travel on each printed.
void RescoreOnFem(const EvolutionSummary& summary, const Evaluator& full, int threads, const std::string& run_dir) {
  const std::vector<int>& fame = summary.hall_of_fame;
  std::vector<Evaluation> rescored(fame.size());
  ParallelFor(static_cast<int>(fame.size()), threads,
              [&](int i) { rescored[i] = full(summary.population[fame[i]].genes); });
  CsvTable table;
  table.header = {"rank", "fitness_reduced_m", "fitness_softlab_fem_m", "failure"};
  std::vector<double> reduced, fem;
  for (size_t i = 0; i < fame.size(); ++i) {
    const Individual& one = summary.population[fame[i]];
    std::string failure = rescored[i].failure;
    std::replace(failure.begin(), failure.end(), ',', ';');  // one cell
    table.rows.push_back({std::to_string(i + 1), FormatNumber(one.fitness),
                          rescored[i].failed ? "" : FormatNumber(rescored[i].fitness), failure});
    if (rescored[i].failed) continue;
    reduced.push_back(one.fitness);
    fem.push_back(rescored[i].fitness);
  }
  const std::string path = JoinPath(run_dir, "rescored.csv");
  WriteFileAtomic(path, table.ToString());
  const Individual& best = summary.population[fame[0]];
  std::cout << "evolve: the hall of fame on softlab-fem: the best travels " << Millimetres(best.fitness)
            << " mm on the reduced body, "
            << (rescored[0].failed ? "fails on softlab-fem (" + rescored[0].failure + ")"
                                   : Millimetres(rescored[0].fitness) + " mm on softlab-fem");
  if (reduced.size() >= 3) {
    std::cout << "; rank correlation (Spearman) of the " << reduced.size() << " gaits' scores "
              << FormatNumber(std::round(RankCorrelation(reduced, fem) * 1000) / 1000);
  }
  std::cout << " -> " << path << "\n";
}

}  // namespace

CommandRunner AddEvolveCommand(CLI::App* app) {
  CLI::App* command = app->add_subcommand(
      "evolve", "Evolve a gait with the paper's genetic algorithm: an open-loop gait of a lumped robot (fitness: "
                "forward travel of the centre of mass per gait period, m) or the spiking controllers of a soft robot "
                "(fitness: forward travel of the centre of mass, or of the leading edge, over --steps, m)");
  struct Args {
    RobotFlags robot;
    GaOptions ga;
    std::string crossover{"uniform"};
    std::string selection{"roulette"};
    std::string period_range{"0.2s:2s"};
    int threads{0};
    std::string run_dir;
    bool resume{false};
    bool quiet{false};
    bool no_step_check{false};
    std::string step_check{"elites"};
    bool evolve_thresholds{false};
    bool neighbour_inputs{false};
    bool shared_networks{false};
    bool mpi{false};
    bool no_rescore{false};
  };
  auto args = std::make_shared<Args>();
  args->robot.Register(command);
  command->add_option("--population", args->ga.population, "genomes per generation")->capture_default_str();
  command->add_option("--generations", args->ga.generations, "generations in all (a resumed run may ask for more)")
      ->capture_default_str();
  command->add_option("--elites", args->ga.elites, "hall of fame copied unchanged into the next generation")
      ->capture_default_str();
  command->add_option("--selection", args->selection,
                      "parents drawn by roulette (weights: fitness shifted by the worst, the paper's) or rank "
                      "(weights: rank, the same pressure whatever the spread)")
      ->capture_default_str();
  command->add_option("--crossover", args->crossover, "uniform, one-point or blend")->capture_default_str();
  command->add_option("--crossover-rate", args->ga.crossover_rate, "probability a selected pair is recombined")
      ->capture_default_str();
  command->add_option("--mutation-rate", args->ga.mutation_rate, "per-gene probability of a Gaussian step")
      ->capture_default_str();
  command->add_option("--mutation-sigma", args->ga.mutation_sigma, "step size as a fraction of the gene's range")
      ->capture_default_str();
  command->add_option("--period-range", args->period_range, "bounds of the gait period, low:high (s, ms)")
      ->capture_default_str();
  command->add_option("--seed", args->ga.seed, "random seed; the same seed gives the same run for any --threads")
      ->capture_default_str();
  command->add_option("--threads", args->threads, "evaluation threads, 0 = all cores")->capture_default_str();
  command->add_option("-o,--output-dir", args->run_dir, "run folder: checkpoint.json, log.csv, hall_of_fame.json, best.json")
      ->required();
  command->add_flag("--resume", args->resume, "continue the run in the folder from its last checkpoint");
  command->add_flag("--quiet", args->quiet, "no progress on stderr");
  command->add_option("--step-check", args->step_check,
                      "elites: every genome that reaches the elites is scored again at half the simulation step "
                      "(the controller's kept) and its fitness is the lower of the two; best: only the best, at the "
                      "end of the run; none: no check")
      ->capture_default_str();
  command->add_flag("--no-step-check", args->no_step_check, "the same as --step-check none");
  command->add_flag("--mpi", args->mpi,
                    "evaluate on MPI ranks (mpirun -np N): rank 0 runs the GA and writes the folder, the others "
                    "evaluate, each with --threads threads; on by itself under mpirun with more than one rank");
  command->add_flag("--no-rescore", args->no_rescore,
                    "soft robots on --model reduced: do not score the final hall of fame again on softlab-fem "
                    "(rescored.csv)");
  command->add_flag("--evolve-thresholds", args->evolve_thresholds,
                    "soft robots: the genome also holds every spiking node's offset and limit");
  command->add_flag("--neighbour-inputs", args->neighbour_inputs,
                    "soft robots: each network also reads the mean muscle length of the group behind its own and "
                    "of the group ahead, so a contraction can pass from gap to gap");
  command->add_flag("--shared-networks", args->shared_networks,
                    "soft robots: every group runs the same networks (the k-th muscle of each group the k-th "
                    "network), so the genome holds one group's");

  return [args, command]() {
    EvolutionOptions options;
    args->ga.crossover = ParseCrossover(args->crossover);
    args->ga.selection = ParseSelection(args->selection);
    const StepCheckMode step_check = args->no_step_check ? StepCheckMode::kNone : ParseStepCheck(args->step_check);
    if (args->no_step_check && command->count("--step-check") > 0) {
      throw UsageError("give --step-check or --no-step-check, not both");
    }
    args->ga.rescore_elites = step_check == StepCheckMode::kElites;
    options.ga = args->ga;
    options.threads = args->threads;
    options.run_dir = args->run_dir;
    options.resume = args->resume;
    options.progress = !args->quiet;
    // Under mpirun every rank parses the same command line and builds the same
    // evaluator; rank 0 runs the GA, the others serve evaluations.
    std::unique_ptr<MpiPool> mpi;
    if (args->mpi || LaunchedRanks() > 1) mpi = std::make_unique<MpiPool>();
    // `halved` scores a genome as `evaluate` does at half the simulation step (the controller's kept);
    // `step_s` is the step, `unit` the fitness's in mm.
    // `finish`, when given, runs after a whole run's step check.
    auto run = [&](const std::string& robot, const std::vector<GeneSpec>& specs, const Evaluator& evaluate,
                   const GenomeDescriber& describe, const Evaluator& halved, double step_s, const std::string& unit,
                   const std::function<void(const EvolutionSummary&)>& finish = nullptr) {
      const bool root = mpi == nullptr || mpi->rank() == 0;
      options.rescore = halved;
      if (mpi) {
        mpi->Handshake(std::string("softlab ") + SOFTLAB_VERSION + "\n" + options.problem.dump() + "\n" +
                           std::to_string(specs.size()) + " genes",
                       ResolveThreadCount(args->threads));
        if (!root) {
          mpi->Serve(evaluate, ResolveThreadCount(args->threads));
          return 0;
        }
        if (mpi->size() > 1) {  // one rank alone evaluates with its threads
          options.evaluate_batch = [&](const std::vector<std::vector<double>>& genomes) { return mpi->Evaluate(genomes); };
        }
      }
      if (!args->quiet) {
        std::cerr << "evolve: robot '" << robot << "', " << specs.size() << " genes, population "
                  << args->ga.population << " x " << args->ga.generations << " generations on "
                  << (mpi && mpi->size() > 1 ? std::to_string(mpi->size() - 1) + " MPI worker ranks of " : std::string())
                  << ResolveThreadCount(args->threads) << " threads\n";
      }
      EvolutionSummary summary;
      StopSignals signals;
      options.stop = &g_stop;
      try {
        summary = RunEvolution(specs, evaluate, describe, options);
      } catch (const std::exception& e) {
        if (mpi) mpi->Fail(e.what());  // the workers stop with the reason
        throw;
      }
      if (mpi) mpi->Stop();
      std::cout << "evolve: " << summary.BriefReport() << "; best.json, hall_of_fame.json, log.csv in "
                << args->run_dir << "\n";
      if (!summary.interrupted && step_check != StepCheckMode::kNone && !summary.hall_of_fame.empty()) {
        StepCheck(summary.population[summary.hall_of_fame[0]], halved, step_s, unit);
      }
      if (!summary.interrupted && finish && !summary.hall_of_fame.empty()) finish(summary);
      if (summary.interrupted) {
        std::cout << "evolve: interrupted after generation " << summary.log.back().generation << " of "
                  << args->ga.generations << ", checkpointed; continue with the same command and --resume\n";
      }
      if (mpi) {
        const MpiStats& m = mpi->stats();
        std::cout << "mpi: " << mpi->size() - 1 << " workers, " << m.batches << " batches, " << m.messages
                  << " messages, " << m.bytes << " bytes; " << FormatNumber(m.evaluate_s) << " s evaluating, "
                  << FormatNumber(m.worker_compute_s) << " s of worker simulation\n";
      }
      return summary.interrupted ? 130 : 0;  // 128 + SIGINT, as shells report it
    };

    std::string material;
    if (args->robot.IsSoft()) {
      if (command->count("--period-range") > 0) throw InputError("--period-range applies to open-loop gaits of lumped robots");
      const SoftRobotModel model = args->robot.LoadSoftModel(&material);
      SnnOptions snn = ModelSnnOptions(model);
      if (args->evolve_thresholds) snn.evolve_thresholds = true;
      if (args->neighbour_inputs) snn.neighbour_inputs = true;
      if (args->shared_networks) snn.shared_networks = true;
      SoftGaitOptions defaults;
      defaults.sim.body = SoftBodyKind::kSoftlabFem;  // the body converged in the step and in SI units
      SoftGaitOptions scoring = args->robot.ToSoftGaitOptions(defaults);
      args->robot.AttachReducedBody(model, &scoring);
      // One world before the run: a missing pbd block fails here, not in every evaluation.
      SoftRobotWorld check(model, scoring.sim);
      // Stored resolved, so a replay on another body keeps the controller's timing.
      scoring.control_dt_s = ControlStep(model, scoring);
      options.problem = {{"robot", model.name},
                         {"robot_sha256", model.source_sha256},
                         {"mesh_sha256", model.mesh_sha256},
                         {"material", material},
                         {"youngs_modulus_pa", model.material.bulk.youngs_modulus_pa},
                         {"density_kg_m3", model.material.bulk.density_kg_m3},
                         {"controller", SnnOptionsJson(snn)},
                         {"evaluation", SoftGaitOptionsJson(scoring)}};
      const GenomeDescriber describe = [&](const std::vector<double>& genes) {
        return SoftGenomeJson(model, material, snn, scoring, genes);
      };
      SoftGaitOptions halved = scoring;
      halved.sim.dt_s = check.dt_s() / 2;
      std::function<void(const EvolutionSummary&)> finish;
      if (scoring.sim.body == SoftBodyKind::kReduced && !args->no_rescore) {
        SoftGaitOptions full = scoring;
        full.sim.body = SoftBodyKind::kSoftlabFem;
        full.sim.reduced = nullptr;
        full.sim.dt_s = check.dt_s();
        finish = [&, full](const EvolutionSummary& summary) {
          RescoreOnFem(summary, SoftGaitEvaluator(model, snn, full), args->threads, args->run_dir);
        };
      }
      return run(model.name, SnnGeneSpecs(model, snn), SoftGaitEvaluator(model, snn, scoring), describe,
                 SoftGaitEvaluator(model, snn, halved), check.dt_s(), "mm", finish);
    }
    if (args->evolve_thresholds) throw InputError("--evolve-thresholds applies to the spiking controllers of soft robots");
    if (args->neighbour_inputs) throw InputError("--neighbour-inputs applies to the spiking controllers of soft robots");
    if (args->shared_networks) throw InputError("--shared-networks applies to the spiking controllers of soft robots");
    const RobotModel model = args->robot.LoadModel(&material);
    if (model.actuators.empty()) throw InputError("robot '" + model.name + "' has no actuators to evolve a gait for");
    const GaitOptions scoring = args->robot.ToGaitOptions();
    const std::vector<double> range = ParseColonRange(args->period_range, Dimension::kTime, "--period-range");
    if (range.size() != 2) throw InputError("--period-range: give low:high, not '" + args->period_range + "'");
    const std::vector<GeneSpec> specs = GaitGeneSpecs(model, range[0], range[1]);

    options.problem = {{"robot", model.name},
                       {"robot_sha256", model.source_sha256},
                       {"material", material},
                       {"youngs_modulus_pa", model.material.youngs_modulus_pa},
                       {"density_kg_m3", model.material.density_kg_m3},
                       {"period_range_s", range},
                       {"evaluation", GaitOptionsJson(scoring)}};
    const Evaluator evaluate = GaitEvaluator(model, scoring);
    const GenomeDescriber describe = [&](const std::vector<double>& genes) {
      return GenomeJson(model, material, GenesToGait(model, genes), scoring);
    };
    GaitOptions halved = scoring;
    halved.dt_s /= 2;
    return run(model.name, specs, evaluate, describe, GaitEvaluator(model, halved), scoring.dt_s, "mm per period");
  };
}

}  // namespace softlab
