// The position-based stretch test and the properties both models share:
// monotone in stiffness, finite everywhere, bit-identical run to run and
// whatever the thread count.

#include <gtest/gtest.h>

#include <cmath>

#include "softlab/sim/stretch.h"
#include "softlab/sim/stretch_batch.h"

namespace softlab {
namespace {

StretchOptions Pbd(double stiffness) {
  StretchOptions o;
  o.model = StretchModel::kPbd;
  o.pbd_stiffness = stiffness;
  o.duration_s = 10.0;
  o.stop_when_settled = true;
  return o;
}

TEST(StretchPbdTest, ElongationDecreasesWithStiffness) {
  double previous = INFINITY;
  for (double stiffness : {0.05, 0.1, 0.2, 0.4, 0.7, 1.0}) {
    const StretchResult result = RunStretch(Pbd(stiffness));
    for (double length : result.curve.length_m) ASSERT_TRUE(std::isfinite(length));
    EXPECT_TRUE(result.summary.settled) << result.summary.BriefReport();
    EXPECT_GT(result.summary.elongation_m, 0.0);
    EXPECT_LT(result.summary.elongation_m, previous) << "stiffness " << stiffness;
    previous = result.summary.elongation_m;
  }
}

TEST(StretchPbdTest, HeavierLoadStretchesMore) {
  StretchOptions o = Pbd(0.5);
  const double light = RunStretch(o).summary.elongation_m;
  o.load_kg = 0.05;
  EXPECT_GT(RunStretch(o).summary.elongation_m, light);
}

TEST(StretchDeterminismTest, SameInputsGiveBitIdenticalCurves) {
  for (StretchModel model : {StretchModel::kPbd, StretchModel::kFem}) {
    StretchOptions o;
    o.model = model;
    o.duration_s = 0.5;
    const StretchResult a = RunStretch(o);
    const StretchResult b = RunStretch(o);
    EXPECT_EQ(a.curve.time_s, b.curve.time_s);
    EXPECT_EQ(a.curve.length_m, b.curve.length_m) << StretchModelName(model);
  }
}

TEST(StretchDeterminismTest, BatchIsIdenticalWhateverTheThreadCount) {
  std::vector<StretchOptions> runs;
  for (double stiffness : {0.2, 0.5, 1.0}) {
    StretchOptions o = Pbd(stiffness);
    o.duration_s = 0.5;
    runs.push_back(o);
  }
  StretchOptions fem;
  fem.duration_s = 0.3;
  runs.push_back(fem);
  const std::vector<StretchOutcome> one = RunStretchBatch(runs, 1);
  const std::vector<StretchOutcome> two = RunStretchBatch(runs, 2);
  ASSERT_EQ(one.size(), two.size());
  for (size_t i = 0; i < one.size(); ++i) {
    ASSERT_TRUE(one[i].ok && two[i].ok);
    EXPECT_EQ(one[i].result.curve.length_m, two[i].result.curve.length_m) << "run " << i;
  }
}

TEST(StretchBatchTest, BlowUpIsKeptAsFailureNotNumber) {
  StretchOptions bad;
  bad.youngs_modulus_pa = 1e3;
  bad.load_kg = 20.0;
  bad.dt_s = 0.02;
  bad.duration_s = 1.0;
  const std::vector<StretchOutcome> outcomes = RunStretchBatch({Pbd(0.5), bad}, 2);
  EXPECT_TRUE(outcomes[0].ok);
  EXPECT_FALSE(outcomes[1].ok);
  EXPECT_NE(outcomes[1].error.find("blew up"), std::string::npos);
}

}  // namespace
}  // namespace softlab
