#include "softlab/sim/stretch_batch.h"

#include "softlab/core/error.h"
#include "softlab/core/parallel.h"

namespace softlab {

std::vector<StretchOutcome> RunStretchBatch(const std::vector<StretchOptions>& runs, int threads) {
  for (size_t i = 0; i < runs.size(); ++i) {
    std::string error;
    if (!runs[i].IsValid(&error)) {
      throw InputError("stretch sweep: run " + std::to_string(i) + ": " + error);
    }
  }
  std::vector<StretchOutcome> outcomes(runs.size());
  ParallelFor(static_cast<int>(runs.size()), threads, [&](int i) {
    try {
      outcomes[i].result = RunStretch(runs[i]);
      outcomes[i].ok = true;
    } catch (const SimulationError& e) {
      outcomes[i].error = e.what();
    }
  });
  return outcomes;
}

}  // namespace softlab
