#pragma once
// Runs the genetic algorithm generation by generation in a run folder, the
// engine of `softlab evolve`. Evaluations run in parallel; results are stored
// by index and the random numbers are drawn only between generations, so a
// seed gives the same run for any thread count. After every generation the
// folder holds (each written atomically):
//   checkpoint.json    everything needed to continue (population, fitness, random state, log)
//   log.csv            generation,best,mean,median,std,evaluations,failures,rescored,wall_s
//   hall_of_fame.json  the elites of the last generation, best first
//   best.json          the best genome
// Resuming continues exactly where the checkpoint stopped; resuming a finished
// run with more generations extends it exactly as if they had been asked for
// from the start. Formats: docs/formats.md.
//
// A fitness found as the best of many noisy scores is biased upwards: a
// genome whose score is its simulation's error is kept for that error. With
// GaOptions::rescore_elites, every genome that reaches the elites is scored a
// second way (`rescore`, in softlab evolve: at half the simulation step) and
// its fitness becomes the lower of its two scores, until the elites are all
// rescored; the elites (and the hall of fame) then carry fitnesses that the
// second scoring confirms.

#include <array>
#include <atomic>
#include <functional>
#include <string>
#include <vector>

#include "softlab/core/json.h"
#include "softlab/evolve/genetic_algorithm.h"

namespace softlab {

struct Evaluation {
  double fitness{0.0};
  bool failed{false};
  std::string failure;
};

/// Scores one genome; must be deterministic and thread-safe, and must not throw for a
/// failed simulation (return failed = true).
using Evaluator = std::function<Evaluation(const std::vector<double>& genes)>;

/// The JSON record of one genome (for best.json and hall_of_fame.json);
/// RunEvolution adds fitness, rank, generation and seed.
using GenomeDescriber = std::function<Json(const std::vector<double>& genes)>;

struct EvolutionOptions {
  GaOptions ga;
  int threads{0};        // 0 = all cores
  std::string run_dir;
  bool resume{false};
  bool progress{true};   // progress on stderr: a live line on a terminal, plain lines otherwise
  Json problem;          // what is evolved and how it is scored; a resumed run must match it
  /// If set, evaluates a generation's genomes instead of `threads` local
  /// threads (results by index; MPI ranks, for example).
  std::function<std::vector<Evaluation>(const std::vector<std::vector<double>>& genomes)> evaluate_batch;
  /// The second scoring of ga.rescore_elites (required with it); run on
  /// `threads` local threads, also when evaluate_batch is set.
  Evaluator rescore;
  /// If set and true after a generation's checkpoint is written, the run
  /// stops there (EvolutionSummary::interrupted); set from a signal handler.
  const std::atomic<bool>* stop{nullptr};
};

struct GenerationStats {
  int generation{0};   // 1-based
  double best{0.0};    // over the valid individuals of the generation
  double mean{0.0};
  double median{0.0};
  double std{0.0};
  int evaluations{0};  // simulations run in this generation (elites are not re-run)
  int failures{0};     // of those, blown up
  int rescored{0};     // elites scored the second way in this generation (ga.rescore_elites)
  double wall_s{0.0};
};

/// The state of a run after `generation` generations, as checkpoint.json holds it.
struct Checkpoint {
  int generation{0};
  std::array<std::string, 4> random_state;  // Random::SaveState words
  std::vector<Individual> population;       // evaluated
  std::vector<GenerationStats> log;
  long evaluations{0};
  long failures{0};
};

/// Parses checkpoint.json text for a run with `options` and `num_genes`
/// genes; InputError "origin: /pointer: what" when it is malformed or was
/// written by a run of another problem or with other GA settings.
Checkpoint ParseCheckpoint(const std::string& text, const std::string& origin, const EvolutionOptions& options,
                           size_t num_genes);

struct EvolutionSummary {
  std::vector<GenerationStats> log;
  std::vector<Individual> population;  // the last generation, evaluated
  std::vector<int> hall_of_fame;       // indices into population, best first
  long evaluations{0};
  long failures{0};
  int generations_run{0};              // by this call (0 when a resumed run was already complete)
  int resumed_from{0};                 // generation of the checkpoint resumed from (0: fresh run)
  double wall_s{0.0};
  bool interrupted{false};             // stopped by options.stop before the last generation

  std::string BriefReport() const;
};

/// Runs (or resumes) an evolution. Throws InputError before any work when
/// the options are invalid, the folder is not writable, a fresh run would
/// overwrite an existing one, or a checkpoint does not match the options.
EvolutionSummary RunEvolution(const std::vector<GeneSpec>& specs, const Evaluator& evaluate,
                              const GenomeDescriber& describe, const EvolutionOptions& options);

/// Calls `parse` on the genome record of best.json text, or of entry `entry`
/// (0-based) of hall_of_fame.json text; InputError "origin: /entries: ..."
/// when the entry does not exist.
void VisitGenomeEntry(const std::string& text, const std::string& origin, int entry,
                      const std::function<void(const JsonField&)>& parse);

/// Statistics of one evaluated population.
GenerationStats ComputeGenerationStats(const std::vector<Individual>& population, int generation);

}  // namespace softlab
