#pragma once
// The paper's spiking controller (Section 3.2): each node is a persistent
// counter with an offset and a limit, one small feed-forward network per
// muscle, and a duty-cycle window that turns the output's spikes into on/off
// actuation. Exact update rules are on each type below and in docs/robots.md.
// Used by the caterpillar's evaluator (soft_gait.h) and the tests.

#include <string>
#include <vector>

#include "softlab/core/json.h"

namespace softlab {

struct SpikingNodeParams {
  double offset{0.0};  // added to the counter every step, before the inputs
  double limit{1.0};   // the counter must exceed this to fire
  double decay{0.1};   // subtracted from the counter on every step it does not fire
};

/// A persistent counter c (starting at 0). Each step, with weighted input sum s:
///   c <- c + offset + s
///   if c > limit: emit one spike, c <- 0 (reset)
///   else:         c <- max(0, c - decay) (the counter persists, never below 0)
class SpikingNode {
 public:
  explicit SpikingNode(const SpikingNodeParams& params) : params_(params) {}
  bool Step(double input_sum);
  double counter() const { return counter_; }

 private:
  SpikingNodeParams params_;
  double counter_{0.0};
};

/// Spikes over the last `window` steps; active while the rate exceeds
/// `threshold` (strictly: 30 of 100 stays inactive at threshold 0.3, 31 activates).
/// Steps before the first are counted as silent.
class DutyCycle {
 public:
  DutyCycle(int window, double threshold);
  /// Adds one step's spike (or silence); returns whether the muscle is active.
  bool Push(bool spike);
  double rate() const { return static_cast<double>(count_) / static_cast<double>(history_.size()); }
  bool active() const;

 private:
  std::vector<char> history_;  // ring buffer
  size_t next_{0};
  int count_{0};
  double threshold_;
};

/// The controller's shape and constants, read from the robot file's
/// "controller" block (each field optional) and stored with every genome.
struct SnnOptions {
  int inputs{4};                  // the four muscle lengths of the muscle's group
  bool neighbour_inputs{false};   // two more inputs: the mean length of the group behind and of the one ahead
  bool shared_networks{false};    // one set of genes per place in a group, the same for every group
  int hidden{3};                  // spiking hidden nodes, fully connected to the inputs
  double weight_range{1.0};       // weight genes lie in [-range, range]
  SpikingNodeParams node;         // every node's offset, limit and decay unless evolved
  bool evolve_thresholds{false};  // genes also hold each node's offset and limit
  double offset_range{0.5};       // evolved offsets lie in [-range, range]
  double min_limit{0.1};          // evolved limits lie in [min, max]
  double max_limit{4.0};
  int window_steps{50};           // duty-cycle window (steps): 0.5 s at softlab-fem's 10 ms
  double duty_threshold{0.3};     // rate above which the muscle is active

  bool IsValid(std::string* error) const;
};

SnnOptions ParseSnnOptions(const JsonField& field);
Json SnnOptionsJson(const SnnOptions& options);

/// Inputs of one network: options.inputs, and 2 more with neighbour_inputs.
int NetworkInputs(const SnnOptions& options);

/// Genes of one network: NetworkInputs x hidden input weights (hidden-major), hidden
/// output weights, then with evolve_thresholds an (offset, limit) pair for
/// each hidden node and the output node.
int GenesPerNetwork(const SnnOptions& options);

/// Where one network's genes lie, in that order. T is double or const double.
template <typename T>
struct NetworkGenes {
  T* input_weights;   // [h * NetworkInputs + i]: hidden node h's weight of input i
  T* output_weights;  // [h]: the output's weight of hidden node h
  T* thresholds;      // [2 k] offset, [2 k + 1] limit of node k (k = hidden: the output); null without
                      // evolve_thresholds
};

/// The layout of the GenesPerNetwork(options) values at `genes`.
template <typename T>
NetworkGenes<T> NetworkGeneLayout(const SnnOptions& options, T* genes) {
  NetworkGenes<T> layout;
  layout.input_weights = genes;
  layout.output_weights = genes + NetworkInputs(options) * options.hidden;
  layout.thresholds = options.evolve_thresholds ? layout.output_weights + options.hidden : nullptr;
  return layout;
}

/// One muscle's network: inputs -> hidden spiking nodes -> one spiking output.
/// A hidden node's input sum is its weighted inputs; the output's is the
/// weighted hidden spikes (1 for a spike, 0 otherwise) of the same step.
class MuscleNetwork {
 public:
  /// `genes` points at GenesPerNetwork(options) values.
  MuscleNetwork(const SnnOptions& options, const double* genes);
  /// One step; `inputs` holds NetworkInputs(options) values. Returns whether the output spiked.
  bool Step(const double* inputs);

 private:
  int inputs_;
  std::vector<double> input_weights_;   // hidden x inputs
  std::vector<double> output_weights_;  // hidden
  std::vector<SpikingNode> hidden_;
  SpikingNode output_;
  std::vector<double> spikes_;
};

}  // namespace softlab
