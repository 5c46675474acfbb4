#pragma once
// Deterministic parallel loops: work item i always computes the same result
// whichever thread runs it, and results are stored by index, so the output is
// identical for any thread count. Used by sweeps and (later) gait evaluation.

#include <functional>

namespace softlab {

/// Number of threads to use: `requested` if > 0, else the machine's cores (at least 1).
int ResolveThreadCount(int requested);

/// Calls body(i) for i in [0, count) on up to `threads` threads (0 = all cores).
/// Items are taken from a shared counter, so long and short items balance.
/// If a body throws, items not yet started are skipped and, after all threads
/// have joined, the exception of the lowest failing index among those that ran
/// is rethrown. Callers that need every item to run catch inside the body.
void ParallelFor(int count, int threads, const std::function<void(int)>& body);

}  // namespace softlab
