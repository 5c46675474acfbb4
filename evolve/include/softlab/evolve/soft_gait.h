#pragma once
// Closed-loop gaits of a soft robot: one spiking network per muscle (the
// paper's caterpillar, Section 3.2), fed the lengths of the muscles of its
// group (and optionally the mean lengths of the neighbouring groups),
// switching its muscle through a duty-cycle window. The genome is all
// networks' weights in muscle order (or, shared, one group's networks that
// every group runs, as repeated segments share one circuit). Fitness: forward (+x) travel of the
// centre of mass (or of the leading edge) over a fixed number of steps.
// Genome files are "softlab.snn_genome/1" (docs/formats.md). Used by
// `softlab evolve` and `softlab replay` for soft robots, and by bench/.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "softlab/core/json.h"
#include "softlab/evolve/evolution.h"
#include "softlab/evolve/spiking_network.h"
#include "softlab/sim/soft_world.h"

namespace softlab {

/// What the fitness measures. The centre of mass moves only when the body
/// does; the leading edge also moves when the body shortens or lengthens,
/// and a gap that friction holds contracted moves it back for good.
enum class SoftFitness { kCentreOfMass, kLeadingEdge };

const char* SoftFitnessName(SoftFitness fitness);  // "com", "leading-edge"
/// InputError naming both choices for any other name.
SoftFitness ParseSoftFitness(const std::string& name);

struct SoftGaitOptions {
  SoftSimOptions sim;
  SoftFitness fitness{SoftFitness::kCentreOfMass};  // forward (+x) travel of what
  int steps{1500};          // scored controller steps (15 s at softlab-fem's 10 ms)
  double settle_s{0.25};    // at rest under gravity before scoring (s), muscles cold
  double control_dt_s{0.0}; // controller step (s), a whole number of simulation steps;
                            // 0 = the simulation step. Lets a gait evolved on the
                            // position-based body (5 ms) replay on the FEM body (1 ms)
                            // with the same controller timing.
  std::string reduced_file;   // the reduced body (sim.body reduced): its file, as given, and
  std::string reduced_sha256; // its SHA-256; the model itself is sim.reduced, loaded by the caller

  bool IsValid(std::string* error) const;
};

Json SoftGaitOptionsJson(const SoftGaitOptions& options);
SoftGaitOptions ParseSoftGaitOptions(const JsonField& field);

/// The controller options of `model`: its file's "controller" block.
SnnOptions ModelSnnOptions(const SoftRobotModel& model);

/// The genome's length: GenesPerNetwork(options) for each muscle, or with
/// shared_networks for each muscle of one group (the k-th muscle of every
/// group then runs the k-th network's genes).
int ControllerGenes(const SoftRobotModel& model, const SnnOptions& options);

/// Genes: GenesPerNetwork(options) per muscle (per muscle of the first group
/// when shared), named "<muscle>.w<h>_<i>"
/// (input i to hidden h; with neighbour_inputs, i = inputs is the group
/// behind and inputs + 1 the group ahead), "<muscle>.v<h>" (hidden h to output) and, when
/// thresholds evolve, "<muscle>.offset<h>"/"<muscle>.limit<h>" (h = hidden
/// count for the output). InputError unless every group has options.inputs muscles.
std::vector<GeneSpec> SnnGeneSpecs(const SoftRobotModel& model, const SnnOptions& options);

/// A network input: the muscle's length scaled so that 1 is its rest length
/// and 0 its fully contracted length, (L - L0 (1 - strain)) / (L0 strain).
double ScaledMuscleLength(const SoftRobotModel& model, int muscle, double length_m);

/// All muscles' networks and duty-cycle windows.
class SoftController {
 public:
  /// InputError when genes has the wrong length or a group the wrong size.
  SoftController(const SoftRobotModel& model, const SnnOptions& options, const std::vector<double>& genes);
  /// Reads the muscle lengths of `world`, steps every network, switches the muscles.
  void Step(SoftRobotWorld* world);
  /// Fraction of the steps so far each muscle was on.
  std::vector<double> OnFraction() const;

 private:
  const SoftRobotModel& model_;
  std::vector<MuscleNetwork> networks_;
  std::vector<DutyCycle> duty_;
  std::vector<std::vector<int>> inputs_;  // per muscle: itself, then the others of its group
  std::vector<int> group_of_;             // per muscle: its group's index in the file
  bool neighbour_inputs_{false};
  std::vector<long> on_steps_;
  long steps_{0};
};

struct SoftGaitResult {
  double travel_m{0.0};             // leading-edge x travel over the scored steps
  double com_travel_m{0.0};         // centre-of-mass x travel over the same steps
  double fitness_m{0.0};            // the one of the two options.fitness names
  double lateral_m{0.0};            // centre-of-mass |y| drift
  std::vector<double> on_fraction;  // per muscle
  double simulated_s{0.0};
  double dt_s{0.0};                 // the simulation step the run took (s)
  double control_dt_s{0.0};         // and the controller's
  bool failed{false};
  std::string failure;
  double wall_s{0.0};
  FemTotals solver;                 // softlab-fem's solver over the run (zero on the other bodies)
};

struct SoftGaitTrace {
  SoftSamples samples;
  SoftGaitResult result;
};

/// The controller step `options` resolve to for `model` (s); InputError
/// unless it is a whole number of simulation steps.
double ControlStep(const SoftRobotModel& model, const SoftGaitOptions& options);

/// Settles, then runs options.steps controller steps, each of
/// control_dt / dt simulation steps. A blow-up returns failed = true with
/// what and when; it never throws for one.

SoftGaitResult EvaluateSoftGait(const SoftRobotModel& model, const SnnOptions& snn,
                                const std::vector<double>& genes, const SoftGaitOptions& options);

/// The same run, sampled at `sample_rate_hz` (from the start of settling).
SoftGaitTrace TraceSoftGait(const SoftRobotModel& model, const SnnOptions& snn, const std::vector<double>& genes,
                            const SoftGaitOptions& options, double sample_rate_hz);

/// The GA's fitness: fitness_m. Holds `model` by reference.
Evaluator SoftGaitEvaluator(const SoftRobotModel& model, const SnnOptions& snn, const SoftGaitOptions& options);

/// A hand-wired crawler, not evolved: the controller options it needs
/// (neighbour inputs and evolved thresholds on, one network per muscle) and
/// its genes. The group at one end (the last in the file with `head_first`,
/// the first otherwise) is a relaxation oscillator: its networks fire while
/// their gap is open, so the gap closes, falls silent, opens again. Every
/// other group's networks fire while their own gap is open and the gap of the
/// neighbour towards that end is closed, so a contraction runs from that end
/// along the body. Each network uses one hidden node: weights 0.3 from its
/// own gap's 4 lengths and offset -0.5 at the pacemaker, 0.25 from them,
/// -1 from the neighbour and offset 0 elsewhere; limits 0.1; the output takes
/// the hidden node's spike (weight 1, limit 0.5). Everything lies within the
/// GA's gene ranges. It shows what the controller can express: the
/// head-first relay crawls forward (bench/caterpillar_bench).
struct HandWiredController {
  SnnOptions options;
  std::vector<double> genes;
};
HandWiredController RelayController(const SoftRobotModel& model, bool head_first);

/// A genome record without fitness: format, robot, hashes, material, controller, evaluation, genes.
Json SoftGenomeJson(const SoftRobotModel& model, const std::string& material, const SnnOptions& snn,
                    const SoftGaitOptions& options, const std::vector<double>& genes);

struct SoftGenomeRecord {
  std::string robot;
  std::string robot_sha256;
  std::string material;
  SnnOptions controller;
  SoftGaitOptions evaluation;
  std::vector<double> genes;
  double fitness{0.0};
  int generation{0};
  int rank{0};
};

/// Reads best.json or entry `entry` (0-based) of hall_of_fame.json of a soft
/// robot; InputError "path: /pointer: what" when malformed, for another
/// robot, or with the wrong number of genes.
SoftGenomeRecord ReadSoftGenomeFile(const std::string& path, const SoftRobotModel& model, int entry = 0);

/// ReadSoftGenomeFile on text already in memory; `origin` names it in errors.
SoftGenomeRecord ParseSoftGenomeJson(const std::string& text, const std::string& origin, const SoftRobotModel& model,
                                     int entry = 0);

}  // namespace softlab
