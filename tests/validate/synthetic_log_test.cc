// Stand-in motion-capture logs: the lead, the noise's spread and the share
// of frames lost match what was asked, and the seed fixes them.

#include <gtest/gtest.h>

#include <cmath>

#include "softlab/core/error.h"
#include "softlab/validate/synthetic_log.h"

namespace softlab {
namespace {

constexpr double kNoiseTolerance = 0.03;  // relative, on the standard deviation of 300,000 draws
constexpr double kGapTolerance = 0.003;   // absolute, on the fraction of 100,000 frames

MocapData Clean(int frames, int markers) {
  MocapData data;
  data.rate_hz = 100.0;
  for (int m = 0; m < markers; ++m) data.labels.push_back("M" + std::to_string(m));
  data.descriptions.assign(markers, "");
  data.units.assign(markers, "mm");
  for (int f = 0; f < frames; ++f) {
    for (int m = 0; m < markers; ++m) data.positions.emplace_back(0.001 * f, 0.01 * m, 0.02);
  }
  data.residuals_m.assign(data.positions.size(), 0.0);
  return data;
}

TEST(SyntheticLogTest, LeadNoiseAndGapsAreWhatWasAsked) {
  const MocapData clean = Clean(10000, 10);
  LogDegradation d;
  d.lead_s = 0.5;
  d.noise_m = 0.001;
  d.gap_fraction = 0.02;
  d.gap_frames = 10;
  const MocapData log = DegradeLog(clean, d);
  const int lead = 50;
  ASSERT_EQ(log.num_frames(), clean.num_frames() + lead);
  ASSERT_EQ(log.labels, clean.labels);
  double sum2 = 0;
  long samples = 0, gaps = 0;
  for (int f = 0; f < log.num_frames(); ++f) {
    for (int m = 0; m < log.num_markers(); ++m) {
      if (log.gap(f, m)) {
        ++gaps;
        continue;
      }
      const Eigen::Vector3d error = log.at(f, m) - clean.at(std::max(0, f - lead), m);
      sum2 += error.squaredNorm();
      samples += 3;
    }
  }
  EXPECT_NEAR(std::sqrt(sum2 / samples), d.noise_m, kNoiseTolerance * d.noise_m);
  // Dropouts of 10 frames starting with probability 0.002 lose 1 - (1 - 0.002)^10 of the frames.
  const double expected = 1.0 - std::pow(1.0 - d.gap_fraction / d.gap_frames, d.gap_frames);
  EXPECT_NEAR(static_cast<double>(gaps) / (log.num_frames() * log.num_markers()), expected, kGapTolerance);
}

TEST(SyntheticLogTest, TheSeedFixesTheLog) {
  const MocapData clean = Clean(500, 3);
  LogDegradation d;
  const MocapData a = DegradeLog(clean, d), b = DegradeLog(clean, d);
  d.seed = 2;
  const MocapData c = DegradeLog(clean, d);
  int same = 0, differ = 0;
  for (size_t i = 0; i < a.positions.size(); ++i) {
    const bool gap = !std::isfinite(a.positions[i].x());
    EXPECT_EQ(gap, !std::isfinite(b.positions[i].x()));
    if (!gap) same += a.positions[i] == b.positions[i];
    if (!gap && std::isfinite(c.positions[i].x())) differ += a.positions[i] != c.positions[i];
  }
  EXPECT_GT(same, 0);
  EXPECT_GT(differ, 0);
  for (size_t i = 0; i < a.positions.size(); ++i) {
    if (std::isfinite(a.positions[i].x())) {
      ASSERT_EQ(a.positions[i], b.positions[i]);
    }
  }
}

TEST(SyntheticLogTest, BadSettingsAreErrors) {
  LogDegradation d;
  d.gap_fraction = 1.0;
  EXPECT_THROW(DegradeLog(Clean(10, 1), d), InputError);
  d = LogDegradation();
  d.noise_m = -1;
  EXPECT_THROW(DegradeLog(Clean(10, 1), d), InputError);
  EXPECT_THROW(DegradeLog(Clean(0, 1), LogDegradation()), InputError);
}

}  // namespace
}  // namespace softlab
