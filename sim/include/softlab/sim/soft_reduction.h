#pragma once
// Training a reduced body (reduced_body.h) for a soft robot: the full
// softlab-fem body run under varied muscle activity (peristaltic waves in
// both directions, each wire alone, random switching), its shapes in the
// body's frame collected as snapshots, a basis of their principal
// components and of the step's response to forces on the body's underside
// (GroundResponseModes), and the ECSW cubature of the Stable Neo-Hookean
// forces on the snapshots' shapes. Deterministic on any thread count (each training run
// is one world; the runs are joined in order).

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "softlab/sim/reduced_body.h"
#include "softlab/sim/soft_robot.h"

namespace softlab {

struct ReductionOptions {
  int modes{24};                    // POD modes kept
  int ground_modes{8};              // and modes of the step's response to forces on the underside
                                    // (GroundResponseModes; on the caterpillar's held-out wave, 24 + 8 modes
                                    // travel 18% farther than softlab-fem, 24 alone 58%, 40 alone 28%)
  double cubature_tolerance{0.01};  // ECSW's relative training error
  int max_elements{400};            // cubature elements at most
  int max_cubature_shapes{150};     // training shapes ECSW fits (evenly taken from the snapshots)
  double seconds{4.0};              // each training run after settling (s)
  double dt_s{0.01};                // softlab-fem's step, and the reduced body's
  int stride{2};                    // a snapshot every this many steps
  uint64_t seed{1};                 // the random switching runs
  int threads{0};                   // 0 = all cores
  ReducedBodyOptions body;

  bool IsValid(std::string* error) const;
};

/// Which wires a training run heats at time t: run 0 the wave from tail to
/// head (0.5 s a group), 1 the reverse, 2 each wire alone for 0.3 s in turn,
/// 3 and up random switching (every 0.2 s each wire on with probability 0.3).
std::vector<bool> TrainingActivity(const SoftRobotModel& model, int run, double t_s, uint64_t seed);

struct ReductionReport {
  int runs{0};
  int snapshots{0};
  int modes{0};                  // in all
  int ground_modes{0};           // of them, the underside's (the rest are the snapshots' principal components)
  double energy_captured{0};     // of the snapshots' shapes, by their principal components
  int elements{0};               // cubature
  double cubature_error{0};      // ECSW's on its training shapes
  double seconds{0};             // wall time
  std::vector<std::string> failures;  // training runs that blew up (their snapshots until then are kept)
};

/// Trains; InputError on invalid options or a robot without muscles.
std::shared_ptr<const ReducedBodyModel> ReduceSoftRobot(const SoftRobotModel& model, const ReductionOptions& options,
                                                        int runs, ReductionReport* report);

/// Activity not used in training, for checks against softlab-fem: 0 a
/// tail-to-head wave of 0.35 s phases (the training waves' are 0.5 s), 1
/// random switching of seed 99 (the law of runs 3 and up).
std::vector<bool> HeldOutActivity(const SoftRobotModel& model, int which, double t_s);

/// The reduced body against softlab-fem under the same activity, both at the
/// reduced body's step, after 0.25 s settling with the wires cold.
struct ReducedComparison {
  double seconds{0};                         // compared, after settling
  double marker_rms_m{0}, marker_max_m{0};   // reduced minus softlab-fem, over every marker and step
  double lead_full_m{0}, lead_reduced_m{0};  // leading-edge travel in x
  double com_full_m{0}, com_reduced_m{0};    // centre-of-mass travel in x
  double full_steps_per_s{0}, reduced_steps_per_s{0};
  double reduced_iterations{0};  // Newton iterations a step
  std::string failure;  // the reduced body's health check when it failed ("" otherwise)
};
using MuscleActivity = std::function<std::vector<bool>(double t_s)>;
ReducedComparison CompareWithFull(const SoftRobotModel& model, std::shared_ptr<const ReducedBodyModel> reduced,
                                  const MuscleActivity& activity, double seconds);

}  // namespace softlab
