#pragma once
// The hand-made peristaltic wave, the reference an evolved caterpillar gait
// is measured against: the wires of one muscle group (one gap) heated
// together for `phase_s`, group after group in file order (tail to head for
// the bundled caterpillar) or the reverse, then one phase at rest, and
// again. On ground with friction a gap's contraction moves the lighter side
// of the body, so a wave from tail to head should advance the robot by
// about one gap contraction per wave, and the reverse wave move it back.
// Run by `softlab caterpillar-wave`, the demo and bench/caterpillar_wave.

#include <string>

#include "softlab/sim/fem_body.h"
#include "softlab/sim/soft_robot.h"
#include "softlab/sim/soft_world.h"

namespace softlab {

struct PeristalticWaveOptions {
  bool tail_to_head{true};  // groups in file order; false: the reverse
  double phase_s{0.5};      // each group heated for this long, then the next (s)
  double seconds{15.0};     // run after settling (s), as an evaluation's 1500 steps of 10 ms
  double settle_s{0.25};    // at rest under gravity first, muscles cold (s), as an evaluation

  bool IsValid(std::string* error) const;
};

struct PeristalticWaveResult {
  double travel_m{0};       // of the leading edge (mean x of its nodes), forward +x
  double com_travel_m{0};   // of the centre of mass
  double contraction_m{0};  // mean shortening of a heated group's wires at the end of its phase
  int waves{0};             // waves completed
  double simulated_s{0};
  double wall_s{0};
  std::string failure;      // the health check's report if the run blew up, else empty
  FemTotals solver;         // softlab-fem's solver totals (zero on the other bodies)
};

/// Runs the wave. InputError on invalid options or a robot without muscle groups.
PeristalticWaveResult RunPeristalticWave(const SoftRobotModel& model, const SoftSimOptions& sim,
                                         const PeristalticWaveOptions& options);

}  // namespace softlab
