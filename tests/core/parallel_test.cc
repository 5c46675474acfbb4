#include "softlab/core/parallel.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

namespace softlab {
namespace {

TEST(ParallelTest, ResultsDoNotDependOnThreadCount) {
  auto run = [](int threads) {
    std::vector<double> out(257);
    ParallelFor(257, threads, [&](int i) {
      double x = i;
      for (int k = 0; k < 1000 + 10 * i; ++k) x = std::sin(x) + 1.0;
      out[i] = x;
    });
    return out;
  };
  const std::vector<double> one = run(1);
  EXPECT_EQ(run(2), one);
  EXPECT_EQ(run(7), one);
}

TEST(ParallelTest, RethrowsTheFailureAfterJoining) {
  EXPECT_THROW(ParallelFor(10, 2,
                           [](int i) {
                             if (i == 3) throw std::runtime_error("item 3");
                           }),
               std::runtime_error);
}

TEST(ParallelTest, ZeroItemsIsANoOp) {
  int calls = 0;
  ParallelFor(0, 4, [&](int) { ++calls; });
  EXPECT_EQ(calls, 0);
  EXPECT_GE(ResolveThreadCount(0), 1);
  EXPECT_EQ(ResolveThreadCount(3), 3);
}

}  // namespace
}  // namespace softlab
