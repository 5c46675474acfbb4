// Seed-sweep statistics: quantiles against hand-computed values, runs of
// different lengths, and log.csv errors that name the line.

#include <gtest/gtest.h>

#include <fstream>

#include "common/temp_folder.h"
#include "softlab/core/error.h"
#include "softlab/evolve/run_comparison.h"

namespace softlab {
namespace {

TEST(RunComparisonTest, QuantilesInterpolateBetweenOrderStatistics) {
  // Sorted 1 2 3 4: the median is 2.5; q1 at position 0.75 is 1.75, q3 at 2.25 is 3.25.
  EXPECT_DOUBLE_EQ(Quantile({4, 1, 3, 2}, 0.5), 2.5);
  EXPECT_DOUBLE_EQ(Quantile({4, 1, 3, 2}, 0.25), 1.75);
  EXPECT_DOUBLE_EQ(Quantile({4, 1, 3, 2}, 0.75), 3.25);
  EXPECT_DOUBLE_EQ(Quantile({7}, 0.25), 7.0);
  EXPECT_DOUBLE_EQ(Quantile({1, 2, 3, 4, 5}, 0.5), 3.0);
  EXPECT_THROW(Quantile({}, 0.5), InputError);
}

TEST(RunComparisonTest, EachGenerationOverTheRunsThatReachedIt) {
  const std::vector<GenerationSpread> s = CompareRuns({{1, 2, 3}, {2, 4}, {3, 6, 9}});
  ASSERT_EQ(s.size(), 3u);
  EXPECT_EQ(s[0].runs, 3);
  EXPECT_DOUBLE_EQ(s[0].median, 2.0);
  EXPECT_DOUBLE_EQ(s[1].median, 4.0);
  EXPECT_DOUBLE_EQ(s[1].q1, 3.0);
  EXPECT_DOUBLE_EQ(s[1].q3, 5.0);
  EXPECT_EQ(s[2].runs, 2);
  EXPECT_DOUBLE_EQ(s[2].median, 6.0);
  EXPECT_DOUBLE_EQ(s[2].min, 3.0);
  EXPECT_DOUBLE_EQ(s[2].max, 9.0);
}

TEST(RunComparisonTest, LogFilesAreReadAndTheirErrorsNamed) {
  const std::string folder = testing::MakeTempFolder("run_comparison");
  const std::string good = folder + "/good.csv", bad = folder + "/bad.csv";
  std::ofstream(good) << "generation,best,mean,median,std,evaluations,failures,wall_s\n1,0.5,0,0,0,10,0,1\n2,0.75,0,0,0,8,0,1\n";
  EXPECT_EQ(ReadBestPerGeneration(good), (std::vector<double>{0.5, 0.75}));
  EXPECT_EQ(ReadLogColumn(good, "evaluations"), (std::vector<double>{10, 8}));
  EXPECT_THROW(ReadLogColumn(good, "speed"), InputError);
  std::ofstream(bad) << "generation,best,mean\n1,0.5,0\n3,0.7,0\n";
  try {
    ReadBestPerGeneration(bad);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), bad + ":3: generation '3' where 2 belongs");
  }
  std::ofstream(bad) << "time,x\n";
  EXPECT_THROW(ReadBestPerGeneration(bad), InputError);
}

}  // namespace
}  // namespace softlab
