#include "softlab/evolve/genetic_algorithm.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "softlab/core/error.h"
#include "softlab/core/io.h"

namespace softlab {

CrossoverKind ParseCrossover(const std::string& name) {
  for (CrossoverKind kind : {CrossoverKind::kUniform, CrossoverKind::kOnePoint, CrossoverKind::kBlend}) {
    if (name == CrossoverName(kind)) return kind;
  }
  throw InputError("unknown crossover '" + name + "' (uniform, one-point, blend)");
}

const char* CrossoverName(CrossoverKind kind) {
  switch (kind) {
    case CrossoverKind::kUniform:
      return "uniform";
    case CrossoverKind::kOnePoint:
      return "one-point";
    case CrossoverKind::kBlend:
      return "blend";
  }
  return "?";
}

SelectionKind ParseSelection(const std::string& name) {
  for (SelectionKind kind : {SelectionKind::kRoulette, SelectionKind::kRank}) {
    if (name == SelectionName(kind)) return kind;
  }
  throw InputError("unknown selection '" + name + "' (roulette, rank)");
}

const char* SelectionName(SelectionKind kind) {
  return kind == SelectionKind::kRank ? "rank" : "roulette";
}

bool GaOptions::IsValid(std::string* error) const {
  auto fail = [error](const std::string& what) {
    *error = what;
    return false;
  };
  if (population < 2) return fail("the population must be at least 2, not " + std::to_string(population));
  if (generations < 1) return fail("at least one generation is needed, not " + std::to_string(generations));
  if (elites < 0 || elites >= population) {
    return fail("elites (" + std::to_string(elites) + ") must be in [0, population " + std::to_string(population) + ")");
  }
  if (!(crossover_rate >= 0 && crossover_rate <= 1)) return fail("the crossover rate must be in [0, 1], not " + FormatNumber(crossover_rate));
  if (!(mutation_rate >= 0 && mutation_rate <= 1)) return fail("the mutation rate must be in [0, 1], not " + FormatNumber(mutation_rate));
  if (!(mutation_sigma > 0 && mutation_sigma <= 1)) return fail("the mutation sigma must be in (0, 1], not " + FormatNumber(mutation_sigma));
  return true;
}

std::vector<double> RandomGenome(const std::vector<GeneSpec>& specs, Random* random) {
  std::vector<double> genes;
  for (const GeneSpec& spec : specs) genes.push_back(ConstrainGene(spec, random->Uniform(spec.low, spec.high)));
  return genes;
}

double ConstrainGene(const GeneSpec& spec, double value) {
  const double range = spec.high - spec.low;
  if (spec.periodic) {
    double x = std::fmod(value - spec.low, range);
    if (x < 0) x += range;
    if (x >= range) x = 0;  // fmod rounding
    return spec.low + x;
  }
  // Reflect at the bounds (a mutation past a bound bounces back), period 2 range.
  double x = std::fmod(value - spec.low, 2 * range);
  if (x < 0) x += 2 * range;
  if (x > range) x = 2 * range - x;
  return spec.low + x;
}

std::vector<double> RouletteWeights(const std::vector<Individual>& population) {
  double low = INFINITY, high = -INFINITY;
  for (const Individual& individual : population) {
    if (individual.failed) continue;
    low = std::min(low, individual.fitness);
    high = std::max(high, individual.fitness);
  }
  std::vector<double> weights(population.size(), 0.0);
  if (!std::isfinite(low)) {
    std::fill(weights.begin(), weights.end(), 1.0);  // nothing valid: uniform
    return weights;
  }
  const double eps = high > low ? 1e-3 * (high - low) : 1.0;
  for (size_t i = 0; i < population.size(); ++i) {
    if (!population[i].failed) weights[i] = population[i].fitness - low + eps;
  }
  return weights;
}

std::vector<double> RankWeights(const std::vector<Individual>& population) {
  std::vector<int> order;
  for (size_t i = 0; i < population.size(); ++i) {
    if (!population[i].failed) order.push_back(static_cast<int>(i));
  }
  std::vector<double> weights(population.size(), 0.0);
  if (order.empty()) {
    std::fill(weights.begin(), weights.end(), 1.0);  // nothing valid: uniform
    return weights;
  }
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return population[a].fitness < population[b].fitness; });
  for (size_t first = 0; first < order.size();) {
    size_t last = first + 1;  // [first, last): equal fitness, sharing the mean of ranks first + 1 to last
    while (last < order.size() && population[order[last]].fitness == population[order[first]].fitness) ++last;
    const double rank = 0.5 * static_cast<double>(first + 1 + last);
    for (size_t k = first; k < last; ++k) weights[order[k]] = rank;
    first = last;
  }
  return weights;
}

std::vector<double> SelectionWeights(const std::vector<Individual>& population, SelectionKind kind) {
  return kind == SelectionKind::kRank ? RankWeights(population) : RouletteWeights(population);
}

int SpinRoulette(const std::vector<double>& weights, Random* random) {
  const double total = std::accumulate(weights.begin(), weights.end(), 0.0);
  double target = random->Uniform() * total;
  for (size_t i = 0; i < weights.size(); ++i) {
    if (weights[i] <= 0) continue;
    if (target < weights[i]) return static_cast<int>(i);
    target -= weights[i];
  }
  // Rounding left the target past the end: the last positive weight.
  for (size_t i = weights.size(); i-- > 0;) {
    if (weights[i] > 0) return static_cast<int>(i);
  }
  return 0;
}

std::vector<int> RankDistinct(const std::vector<Individual>& population, int count) {
  std::vector<int> order;
  for (size_t i = 0; i < population.size(); ++i) {
    if (population[i].evaluated && !population[i].failed) order.push_back(static_cast<int>(i));
  }
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return population[a].fitness > population[b].fitness; });
  std::vector<int> ranked;
  for (int i : order) {
    if (static_cast<int>(ranked.size()) >= count) break;
    const bool duplicate = std::any_of(ranked.begin(), ranked.end(),
                                       [&](int j) { return population[j].genes == population[i].genes; });
    if (!duplicate) ranked.push_back(i);
  }
  return ranked;
}

std::vector<Individual> Breed(const std::vector<Individual>& population, const std::vector<GeneSpec>& specs,
                              const GaOptions& options, Random* random) {
  std::vector<Individual> next;
  for (int i : RankDistinct(population, options.elites)) next.push_back(population[i]);

  const std::vector<double> weights = SelectionWeights(population, options.selection);
  const size_t n = specs.size();
  auto mutate = [&](std::vector<double>* genes) {
    for (size_t k = 0; k < n; ++k) {
      if (random->Uniform() < options.mutation_rate) {
        (*genes)[k] += options.mutation_sigma * (specs[k].high - specs[k].low) * random->Normal();
      }
      (*genes)[k] = ConstrainGene(specs[k], (*genes)[k]);
    }
  };
  while (static_cast<int>(next.size()) < options.population) {
    std::vector<double> a = population[SpinRoulette(weights, random)].genes;
    std::vector<double> b = population[SpinRoulette(weights, random)].genes;
    if (random->Uniform() < options.crossover_rate) {
      switch (options.crossover) {
        case CrossoverKind::kUniform:
          for (size_t k = 0; k < n; ++k) {
            if (random->Uniform() < 0.5) std::swap(a[k], b[k]);
          }
          break;
        case CrossoverKind::kOnePoint: {
          const size_t cut = n > 1 ? 1 + random->UniformInt(static_cast<int>(n - 1)) : 0;
          for (size_t k = cut; k < n; ++k) std::swap(a[k], b[k]);
          break;
        }
        case CrossoverKind::kBlend:
          for (size_t k = 0; k < n; ++k) {
            const double u = random->Uniform();
            const double x = a[k], y = b[k];
            a[k] = x + u * (y - x);
            b[k] = y + u * (x - y);
          }
          break;
      }
    }
    mutate(&a);
    mutate(&b);
    for (std::vector<double>* child : {&a, &b}) {
      if (static_cast<int>(next.size()) >= options.population) break;
      Individual individual;
      individual.genes = *child;
      next.push_back(individual);
    }
  }
  return next;
}

}  // namespace softlab
