#pragma once
// The genetic algorithm of the paper (Section 2.2): a population of real-valued
// genomes, an elitist hall of fame copied unchanged into the next generation,
// and the rest bred by roulette-wheel selection, crossover and mutation. This
// file holds the operators (pure functions of the population and a Random);
// evolution.h runs generations with checkpoints.
//
// Roulette needs non-negative weights and robots can walk backwards, so
// fitness is shifted per generation: w_i = f_i - f_min + eps, with f_min the
// worst valid fitness of the generation and eps = 1e-3 (f_max - f_min) (or
// equal weights when all fitness values are equal). Failed evaluations (blown-up
// simulations) get weight 0 and never become elites.
// The shift makes the selection pressure hang on the worst genome: when one
// walks far backwards, every other weight is about -f_min and the best is
// drawn hardly more often than the average. Rank selection (an option, not
// the paper's) spins the same wheel with w_i = the rank of f_i among the
// valid genomes (1 for the worst, equal fitness sharing the mean rank): the
// best is drawn about twice as often as the average, whatever the spread.

#include <string>
#include <vector>

#include "softlab/core/random.h"

namespace softlab {

/// One gene: its range and whether it wraps around (a phase in [0, 1)).
struct GeneSpec {
  std::string name;
  double low{0.0};
  double high{1.0};
  bool periodic{false};  // true: values wrap modulo the range; false: reflected back into it
};

enum class CrossoverKind { kUniform, kOnePoint, kBlend };

/// "uniform", "one-point", "blend"; InputError otherwise.
CrossoverKind ParseCrossover(const std::string& name);
const char* CrossoverName(CrossoverKind kind);

enum class SelectionKind { kRoulette, kRank };

/// "roulette", "rank"; InputError otherwise.
SelectionKind ParseSelection(const std::string& name);
const char* SelectionName(SelectionKind kind);

struct GaOptions {
  int population{200};
  int generations{150};
  int elites{10};               // the hall of fame copied unchanged
  SelectionKind selection{SelectionKind::kRoulette};  // the weights the parents are drawn with
  CrossoverKind crossover{CrossoverKind::kUniform};
  double crossover_rate{0.8};   // probability that a pair is recombined (else copied)
  double mutation_rate{0.15};   // per-gene probability of a Gaussian step
  double mutation_sigma{0.1};   // step standard deviation, as a fraction of the gene's range
  uint64_t seed{1};
  bool rescore_elites{false};   // every genome that reaches the elites is scored a second way
                                // (evolution.h); its fitness is then the lower of the two

  /// False with a message naming the option and its value when out of range.
  bool IsValid(std::string* error) const;
};

struct Individual {
  std::vector<double> genes;  // #genes
  double fitness{0.0};        // meaningful when evaluated and not failed
  bool evaluated{false};
  bool failed{false};
  std::string failure;        // why it failed
  // With GaOptions::rescore_elites: scored the second way, and both scores
  // (fitness is then the lower).
  bool rescored{false};
  double fitness_scored{0.0};
  double fitness_rescored{0.0};
};

/// A genome drawn uniformly within the specs.
std::vector<double> RandomGenome(const std::vector<GeneSpec>& specs, Random* random);

/// Wraps periodic genes and reflects the others into range.
double ConstrainGene(const GeneSpec& spec, double value);

/// Roulette weights (#population), shifted as described above.
std::vector<double> RouletteWeights(const std::vector<Individual>& population);

/// Rank weights (#population) as described above; 0 for failed genomes.
std::vector<double> RankWeights(const std::vector<Individual>& population);

/// The weights of `kind`.
std::vector<double> SelectionWeights(const std::vector<Individual>& population, SelectionKind kind);

/// Index drawn with probability proportional to weights (sum > 0).
int SpinRoulette(const std::vector<double>& weights, Random* random);

/// Indices of the best `count` valid individuals, best first; individuals
/// with genes equal to a better one are skipped; ties keep population order.
std::vector<int> RankDistinct(const std::vector<Individual>& population, int count);

/// The next generation: the elites (copied, still evaluated) first, then
/// population - #elites offspring (not evaluated). Requires every
/// individual of `population` to be evaluated.
std::vector<Individual> Breed(const std::vector<Individual>& population, const std::vector<GeneSpec>& specs,
                              const GaOptions& options, Random* random);

}  // namespace softlab
