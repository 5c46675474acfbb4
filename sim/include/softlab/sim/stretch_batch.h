#pragma once
// Many independent stretch runs at once (Figures 6 and 7 sweep stiffness,
// specimen and resolution): one Bullet world per run, runs spread over threads,
// results stored by index so the output is the same for any thread count. A
// run that blows up is kept as a failure with its message, never as a number.

#include <string>
#include <vector>

#include "softlab/sim/stretch.h"

namespace softlab {

struct StretchOutcome {
  bool ok{false};
  StretchResult result;  // valid when ok
  std::string error;     // the SimulationError message when !ok
};

/// Runs every set of options; `threads` = 0 uses all cores. Invalid options
/// throw InputError before anything runs (naming the run's index).
std::vector<StretchOutcome> RunStretchBatch(const std::vector<StretchOptions>& runs, int threads);

}  // namespace softlab
