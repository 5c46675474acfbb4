#pragma once
// Tests whose work is many simulated runs (a fit with the simulator in the
// loop) or many simulated seconds of softlab's own bodies skip in the
// sanitized, coverage-instrumented build, where a run is about 60 to 100 times
// slower; the normal build runs them, and the sanitized one still runs
// everything they call on the lighter tests.

#include <gtest/gtest.h>

#ifdef SOFTLAB_SANITIZED_BUILD
#define SOFTLAB_SKIP_WHEN_SANITIZED() \
  GTEST_SKIP() << "many simulations: run in the normal build (the sanitized one is about 100x slower)"
#else
#define SOFTLAB_SKIP_WHEN_SANITIZED() \
  do {                                \
  } while (false)
#endif
