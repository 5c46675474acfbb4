#include "softlab/evolve/evolution.h"

#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>

#include "softlab/core/error.h"
#include "softlab/core/io.h"
#include "softlab/core/parallel.h"
#include "softlab/core/random.h"

namespace softlab {
namespace {

using Clock = std::chrono::steady_clock;

Json NumberOrNull(double value) {
  if (!std::isfinite(value)) return nullptr;
  return value;
}

Json OptionsJson(const GaOptions& ga) {
  return {{"population", ga.population},         {"elites", ga.elites},
          {"selection", SelectionName(ga.selection)},
          {"crossover", CrossoverName(ga.crossover)}, {"crossover_rate", ga.crossover_rate},
          {"mutation_rate", ga.mutation_rate},   {"mutation_sigma", ga.mutation_sigma},
          {"seed", std::to_string(ga.seed)},        {"rescore_elites", ga.rescore_elites}};
}

// `evaluate(genes)`, a thrown error a failed evaluation that says why.
Evaluation EvaluateGuarded(const Evaluator& evaluate, const std::vector<double>& genes) {
  try {
    return evaluate(genes);
  } catch (const std::exception& e) {
    Evaluation failed;
    failed.failed = true;
    failed.failure = e.what();
    return failed;
  }
}

// A rescored genome's two scores, in its record.
void AddRescoredScores(const Individual& individual, Json* json) {
  if (!individual.rescored) return;
  (*json)["fitness_scored"] = NumberOrNull(individual.fitness_scored);
  (*json)["fitness_rescored"] = NumberOrNull(individual.fitness_rescored);
}

Json IndividualJson(const Individual& individual) {
  Json json = {{"genes", individual.genes},
               {"fitness", individual.failed ? Json(nullptr) : NumberOrNull(individual.fitness)},
               {"failed", individual.failed}};
  if (individual.failed) json["failure"] = individual.failure;
  AddRescoredScores(individual, &json);
  return json;
}

Json StatsJson(const GenerationStats& s) {
  return {{"generation", s.generation}, {"best", NumberOrNull(s.best)},     {"mean", NumberOrNull(s.mean)},
          {"median", NumberOrNull(s.median)}, {"std", NumberOrNull(s.std)}, {"evaluations", s.evaluations},
          {"failures", s.failures},       {"wall_s", s.wall_s},         {"rescored", s.rescored}};
}

double NumberOrNan(const JsonField& field, const std::string& key) {
  return field.Has(key) ? field[key].Number() : NAN;
}


std::string LogCsv(const std::vector<GenerationStats>& log) {
  CsvTable table;
  table.header = {"generation", "best", "mean", "median", "std", "evaluations", "failures", "rescored", "wall_s"};
  for (const GenerationStats& s : log) {
    table.rows.push_back({std::to_string(s.generation), FormatNumber(s.best), FormatNumber(s.mean),
                          FormatNumber(s.median), FormatNumber(s.std), std::to_string(s.evaluations),
                          std::to_string(s.failures), std::to_string(s.rescored), FormatNumber(s.wall_s)});
  }
  return table.ToString();
}

// Progress on stderr: one live line on a terminal, a plain line per generation otherwise.
class Progress {
 public:
  explicit Progress(bool enabled) : enabled_(enabled), live_(enabled && isatty(STDERR_FILENO)) {}
  void Generation(const GenerationStats& s, int total, double evaluations_per_s, double left_s) {
    if (!enabled_) return;
    char line[256];
    std::snprintf(line, sizeof(line), "generation %d/%d  best %.6g  mean %.6g  %.1f evaluations/s  %s left",
                  s.generation, total, s.best, s.mean, evaluations_per_s, Duration(left_s).c_str());
    if (live_) {
      std::cerr << "\r" << line << "\033[K" << std::flush;
    } else {
      std::cerr << line << "\n";
    }
  }
  void Done() {
    if (live_) std::cerr << "\n";
  }

 private:
  static std::string Duration(double s) {
    char text[32];
    const long total = std::lround(std::max(0.0, s));
    if (total >= 3600) {
      std::snprintf(text, sizeof(text), "%ldh%02ldm", total / 3600, total / 60 % 60);
    } else {
      std::snprintf(text, sizeof(text), "%ldm%02lds", total / 60, total % 60);
    }
    return text;
  }
  bool enabled_;
  bool live_;
};

}  // namespace

void VisitGenomeEntry(const std::string& text, const std::string& origin, int entry,
                      const std::function<void(const JsonField&)>& parse) {
  const Json json = ParseJsonText(text, origin);
  const JsonField root(json, origin);
  if (root.Has("format") && root.json()["format"] == "softlab.hall_of_fame/1") {
    const JsonField entries = root["entries"];
    if (entry < 0 || entry >= static_cast<int>(entries.size())) {
      entries.Fail("has " + std::to_string(entries.size()) + " genomes; entry " + std::to_string(entry + 1) +
                   " asked for");
    }
    parse(entries.At(entry));
    return;
  }
  if (entry != 0) root.Fail("a genome file holds one genome");
  parse(root);
}

GenerationStats ComputeGenerationStats(const std::vector<Individual>& population, int generation) {
  GenerationStats s;
  s.generation = generation;
  std::vector<double> values;
  for (const Individual& individual : population) {
    if (individual.evaluated && !individual.failed) values.push_back(individual.fitness);
  }
  if (values.empty()) {
    s.best = s.mean = s.median = s.std = NAN;
    return s;
  }
  std::sort(values.begin(), values.end());
  const size_t n = values.size();
  s.best = values.back();
  double sum = 0;
  for (double v : values) sum += v;
  s.mean = sum / n;
  s.median = n % 2 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
  double squares = 0;
  for (double v : values) squares += (v - s.mean) * (v - s.mean);
  s.std = std::sqrt(squares / n);
  return s;
}

std::string EvolutionSummary::BriefReport() const {
  char text[512];
  const double best = log.empty() ? NAN : log.back().best;
  std::snprintf(text, sizeof(text),
                "%d generations (%d run now%s), %ld evaluations, %ld failed, best fitness %.6g, %.1f s",
                log.empty() ? 0 : log.back().generation, generations_run,
                resumed_from > 0 ? (", resumed from generation " + std::to_string(resumed_from)).c_str() : "",
                evaluations, failures, best, wall_s);
  return text;
}

Checkpoint ParseCheckpoint(const std::string& text, const std::string& origin, const EvolutionOptions& options,
                           size_t num_genes) {
  const Json json = ParseJsonText(text, origin);
  const JsonField root(json, origin);
  RequireFormat(root, "softlab.checkpoint/1", "checkpoint");
  // The run must be the same problem with the same operators; only the
  // number of generations may change.
  if (root["problem"].json() != options.problem) {
    root["problem"].Fail("this run evolved a different problem (robot, material or scoring); start a new folder");
  }
  const Json ours = OptionsJson(options.ga);
  for (auto it = ours.begin(); it != ours.end(); ++it) {
    // Checkpoints from before the selection option drew by roulette.
    if (it.key() == "selection" && !root["options"].Has("selection")) {
      if (options.ga.selection == SelectionKind::kRoulette) continue;
      root["options"].Fail("the run drew parents by roulette, this call asks for " + it.value().dump() +
                           "; resume with the same settings");
    }
    // ... and from before rescoring did not rescore its elites.
    if (it.key() == "rescore_elites" && !root["options"].Has("rescore_elites")) {
      if (!options.ga.rescore_elites) continue;
      root["options"].Fail("the run did not score its elites again, this call asks it to; resume with the same "
                           "settings (softlab evolve: --step-check best)");
    }
    const JsonField theirs = root["options"][it.key()];
    if (theirs.json() != it.value()) {
      theirs.Fail("the run used " + theirs.json().dump() + ", this call asks for " + it.value().dump() +
                  "; resume with the same settings");
    }
  }
  Checkpoint checkpoint;
  checkpoint.generation = root["generation"].Integer();
  if (checkpoint.generation < 1) root["generation"].Fail("must be at least 1");
  const JsonField state = root["random_state"];
  if (state.size() != 4) state.Fail("must be 4 words");
  for (size_t i = 0; i < 4; ++i) checkpoint.random_state[i] = state.At(i).String();
  try {
    Random(0).LoadState(checkpoint.random_state);
  } catch (const InputError& e) {
    state.Fail(e.what());
  }
  const JsonField population = root["population"];
  if (static_cast<int>(population.size()) != options.ga.population) population.Fail("wrong population size");
  for (size_t i = 0; i < population.size(); ++i) {
    const JsonField item = population.At(i);
    Individual individual;
    individual.genes = item["genes"].Numbers(num_genes);
    individual.evaluated = true;
    individual.failed = item["failed"].Bool();
    if (individual.failed) {
      individual.fitness = -INFINITY;
      individual.failure = item.StringOr("failure", "");
    } else {
      individual.fitness = item["fitness"].Number();
    }
    if (item.Has("fitness_rescored")) {
      individual.rescored = true;
      individual.fitness_scored = NumberOrNan(item, "fitness_scored");
      individual.fitness_rescored = NumberOrNan(item, "fitness_rescored");
    }
    checkpoint.population.push_back(individual);
  }
  const JsonField log = root["log"];
  for (size_t i = 0; i < log.size(); ++i) {
    const JsonField row = log.At(i);
    GenerationStats s;
    s.generation = row["generation"].Integer();
    s.best = NumberOrNan(row, "best");
    s.mean = NumberOrNan(row, "mean");
    s.median = NumberOrNan(row, "median");
    s.std = NumberOrNan(row, "std");
    s.evaluations = row["evaluations"].Integer();
    s.failures = row["failures"].Integer();
    s.wall_s = row["wall_s"].Number();
    s.rescored = row.Has("rescored") ? row["rescored"].Integer() : 0;
    checkpoint.log.push_back(s);
  }
  checkpoint.evaluations = root["evaluations"].Count();
  checkpoint.failures = root["failures"].Count();
  return checkpoint;
}

EvolutionSummary RunEvolution(const std::vector<GeneSpec>& specs, const Evaluator& evaluate,
                              const GenomeDescriber& describe, const EvolutionOptions& options) {
  std::string error;
  if (!options.ga.IsValid(&error)) throw InputError(error);
  if (options.ga.rescore_elites && !options.rescore) throw InputError("rescoring the elites needs a second scoring");
  if (specs.empty()) throw InputError("the genome has no genes");
  const std::string checkpoint_path = JoinPath(options.run_dir, "checkpoint.json");
  MakeDirectories(options.run_dir);
  CheckWritable(checkpoint_path);
  const bool exists = static_cast<bool>(std::ifstream(checkpoint_path));
  if (options.resume && !exists) {
    throw InputError("cannot resume: '" + checkpoint_path + "' does not exist");
  }
  if (!options.resume && exists) {
    throw InputError("'" + options.run_dir +
                     "' already holds a run (checkpoint.json); pass --resume to continue it or choose another folder");
  }

  const auto start = Clock::now();
  Random random(options.ga.seed);
  EvolutionSummary summary;
  std::vector<Individual> population;
  int generation = 0;
  if (options.resume) {
    Checkpoint checkpoint = ParseCheckpoint(ReadFileBytes(checkpoint_path), checkpoint_path, options, specs.size());
    random.LoadState(checkpoint.random_state);
    population = std::move(checkpoint.population);
    summary.log = std::move(checkpoint.log);
    summary.evaluations = checkpoint.evaluations;
    summary.failures = checkpoint.failures;
    generation = checkpoint.generation;
    summary.resumed_from = generation;
  }

  // Writes the run folder after a generation: checkpoint last, so a crash
  // in between leaves an older but consistent checkpoint.
  auto save = [&]() {
    const std::vector<int> ranked = RankDistinct(population, std::max(1, options.ga.elites));
    auto record = [&](int index, int rank) {
      Json json = describe(population[index].genes);
      json["fitness"] = population[index].fitness;
      AddRescoredScores(population[index], &json);
      json["rank"] = rank;
      json["generation"] = generation;
      json["seed"] = std::to_string(options.ga.seed);
      return json;
    };
    Json hall = Json::array();
    for (size_t r = 0; r < ranked.size(); ++r) hall.push_back(record(ranked[r], static_cast<int>(r) + 1));
    WriteFileAtomic(JoinPath(options.run_dir, "log.csv"), LogCsv(summary.log));
    const Json hall_json = {{"format", "softlab.hall_of_fame/1"}, {"generation", generation},
                            {"seed", std::to_string(options.ga.seed)}, {"entries", hall}};
    WriteFileAtomic(JoinPath(options.run_dir, "hall_of_fame.json"), hall_json.dump(2) + "\n");
    if (!ranked.empty()) WriteFileAtomic(JoinPath(options.run_dir, "best.json"), hall[0].dump(2) + "\n");
    Json individuals = Json::array();
    for (const Individual& individual : population) individuals.push_back(IndividualJson(individual));
    Json log = Json::array();
    for (const GenerationStats& s : summary.log) log.push_back(StatsJson(s));
    const auto state = random.SaveState();
    const Json checkpoint = {{"format", "softlab.checkpoint/1"},
                             {"problem", options.problem},
                             {"options", OptionsJson(options.ga)},
                             {"generation", generation},
                             {"random_state", {state[0], state[1], state[2], state[3]}},
                             {"evaluations", summary.evaluations},
                             {"failures", summary.failures},
                             {"population", individuals},
                             {"log", log}};
    WriteFileAtomic(checkpoint_path, checkpoint.dump(1) + "\n");
  };

  // Evaluates the individuals not yet evaluated, in parallel, stored by index.
  auto evaluate_all = [&](GenerationStats* stats) {
    std::vector<int> todo;
    for (size_t i = 0; i < population.size(); ++i) {
      if (!population[i].evaluated) todo.push_back(static_cast<int>(i));
    }
    auto store = [](Individual* individual, const Evaluation& result) {
      individual->evaluated = true;
      individual->failed = result.failed || !std::isfinite(result.fitness);
      individual->fitness = individual->failed ? -INFINITY : result.fitness;
      individual->failure = result.failed ? result.failure : (individual->failed ? "non-finite fitness" : "");
    };
    if (options.evaluate_batch) {
      std::vector<std::vector<double>> genomes;
      for (int i : todo) genomes.push_back(population[i].genes);
      const std::vector<Evaluation> results = options.evaluate_batch(genomes);
      for (size_t k = 0; k < todo.size(); ++k) store(&population[todo[k]], results.at(k));
    } else {
      ParallelFor(static_cast<int>(todo.size()), options.threads,
                  [&](int k) { store(&population[todo[k]], EvaluateGuarded(evaluate, population[todo[k]].genes)); });
    }
    stats->evaluations = static_cast<int>(todo.size());
    for (int i : todo) stats->failures += population[i].failed ? 1 : 0;
  };

  // Scores the elites not yet rescored the second way, their fitness the
  // lower of the two, until the elites are all rescored.
  auto rescore_elites = [&](GenerationStats* stats) {
    if (!options.ga.rescore_elites) return;
    for (;;) {
      std::vector<int> todo;
      for (int i : RankDistinct(population, std::max(1, options.ga.elites))) {
        if (!population[i].rescored) todo.push_back(i);
      }
      if (todo.empty()) return;
      std::vector<Evaluation> results(todo.size());
      ParallelFor(static_cast<int>(todo.size()), options.threads,
                  [&](int k) { results[k] = EvaluateGuarded(options.rescore, population[todo[k]].genes); });
      for (size_t k = 0; k < todo.size(); ++k) {
        Individual& individual = population[todo[k]];
        const Evaluation& result = results[k];
        individual.rescored = true;
        individual.fitness_scored = individual.fitness;
        individual.fitness_rescored = result.failed ? -INFINITY : result.fitness;
        if (result.failed || !std::isfinite(result.fitness)) {
          individual.failed = true;
          individual.fitness = -INFINITY;
          individual.failure = "scored again: " + (result.failed ? result.failure : std::string("non-finite fitness"));
        } else {
          individual.fitness = std::min(individual.fitness, result.fitness);
        }
      }
      stats->rescored += static_cast<int>(todo.size());
    }
  };

  Progress progress(options.progress);
  const int total = options.ga.generations;
  int run_now = 0;
  while (generation < total) {
    const auto generation_start = Clock::now();
    if (generation == 0) {
      population.assign(options.ga.population, Individual());
      for (Individual& individual : population) individual.genes = RandomGenome(specs, &random);
    } else {
      population = Breed(population, specs, options.ga, &random);
    }
    GenerationStats counts;
    evaluate_all(&counts);
    rescore_elites(&counts);
    ++generation;
    ++run_now;
    GenerationStats stats = ComputeGenerationStats(population, generation);
    stats.evaluations = counts.evaluations;
    stats.failures = counts.failures;
    stats.rescored = counts.rescored;
    stats.wall_s = std::chrono::duration<double>(Clock::now() - generation_start).count();
    summary.log.push_back(stats);
    summary.evaluations += stats.evaluations;
    summary.failures += stats.failures;
    save();
    // Time left at the latest generation's rate: evaluations slow down as controllers grow busier.
    const double rate = stats.evaluations / std::max(stats.wall_s, 1e-9);
    const int per_generation = options.ga.population - std::min(options.ga.elites, options.ga.population);
    progress.Generation(stats, total, rate,
                        stats.evaluations > 0 ? per_generation * (total - generation) / rate : 0.0);
    if (options.stop != nullptr && options.stop->load() && generation < total) {
      summary.interrupted = true;
      break;
    }
  }
  progress.Done();
  if (run_now == 0 && !population.empty()) save();  // a resumed, finished run: refresh the outputs
  summary.population = population;
  summary.hall_of_fame = RankDistinct(population, std::max(1, options.ga.elites));
  summary.generations_run = run_now;
  summary.wall_s = std::chrono::duration<double>(Clock::now() - start).count();
  return summary;
}

}  // namespace softlab
