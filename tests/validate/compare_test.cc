// Known answers for the comparison: a trajectory moved by a known rotation,
// translation and time offset, with noise and gaps, is registered back; a
// trace whose travel is scaled gives that scale as the distance ratio.

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <random>

#include "softlab/core/error.h"
#include "softlab/validate/compare.h"
#include "softlab/validate/mocap_files.h"

namespace softlab {
namespace {

// A crawling six-marker robot: travel along x at 10 mm/s with a 1.2 s body
// wave that changes the markers' spacing (what the time alignment locks on).
MocapData Simulated(double travel_scale) {
  MocapData data;
  data.rate_hz = 100;
  data.labels = {"M1", "M2", "M3", "M4", "M5", "M6"};
  const double xs[6] = {-0.086, -0.064, -0.014, 0.014, 0.064, 0.086};
  for (int f = 0; f < 600; ++f) {
    const double t = f / 100.0;
    for (int m = 0; m < 6; ++m) {
      const double wave = 0.003 * std::sin(2 * M_PI * t / 1.2 - m);
      data.positions.push_back(Eigen::Vector3d(xs[m] + travel_scale * 0.01 * t + wave, (m % 2 ? 1 : -1) * 0.012,
                                               0.0275 + 0.002 * std::sin(2 * M_PI * t / 1.2 + m)));
      data.residuals_m.push_back(0);
    }
  }
  return data;
}

constexpr double kTrueLag = 0.37;  // s
const Eigen::Vector3d kShift(0.4, -0.25, 0.8);

// The measured log: the (scaled) trace, rotated and shifted, delayed by the
// lag, 0.5 mm noise, 3% gaps, with a Nexus subject prefix.
MocapData Measured(double travel_scale, Eigen::Matrix3d* rotation) {
  const MocapData sim = Simulated(travel_scale);
  *rotation = (Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitX()))
                  .toRotationMatrix();
  MocapData measured;
  measured.rate_hz = 100;
  for (const std::string& label : sim.labels) measured.labels.push_back("Robot:" + label);
  std::mt19937 random(4);
  std::normal_distribution<double> noise(0.0, 0.0005 / std::sqrt(3.0));  // 0.5 mm rms in 3D
  std::uniform_real_distribution<double> uniform(0, 1);
  const int delay = static_cast<int>(std::lround(kTrueLag * 100));
  for (int f = 0; f < 600; ++f) {
    const int source = std::clamp(f - delay, 0, 599);
    for (int m = 0; m < 6; ++m) {
      Eigen::Vector3d p = *rotation * sim.at(source, m) + kShift;
      p += Eigen::Vector3d(noise(random), noise(random), noise(random));
      measured.positions.push_back(uniform(random) < 0.03 ? Eigen::Vector3d::Constant(NAN) : p);
      measured.residuals_m.push_back(0);
    }
  }
  return measured;
}

TEST(CompareTest, RecoversLagTransformAndNoise) {
  Eigen::Matrix3d rotation;
  const MocapData measured = Measured(1.0, &rotation);
  CompareOptions options;
  options.period_s = 1.2;
  const Comparison c = CompareTrajectories(measured, Simulated(1.0), options);
  EXPECT_NEAR(c.time_lag_s, kTrueLag, 0.01);  // within one frame
  // The fitted transform undoes the applied one: within 0.5 degrees and 1 mm.
  const Eigen::Matrix3d residual = c.rotation * rotation;
  EXPECT_LT(Eigen::AngleAxisd(residual).angle(), 0.5 * M_PI / 180);
  EXPECT_LT((c.rotation * kShift + c.translation).norm(), 1e-3);
  EXPECT_NEAR(c.rmse_m, 0.0005, 0.0002);
  EXPECT_NEAR(c.distance_ratio, 1.0, 0.02);
  EXPECT_GT(c.gaps, 0);
  for (const MarkerComparison& m : c.markers) {
    EXPECT_EQ("Robot:" + m.simulated, m.measured);
    EXPECT_GT(m.r_x, 0.99);
  }
}

TEST(CompareTest, C3dAndNexusCopiesOfOneLogGiveTheSameMetrics) {
  Eigen::Matrix3d rotation;
  const MocapData measured = Measured(1.0, &rotation);
  const MocapData from_c3d = ParseC3d(C3dBytes(measured, {C3dProcessor::kDec, true, "mm"}), "log.c3d");
  const MocapData from_csv = ParseNexusCsv(NexusCsv(measured), "log.csv");
  CompareOptions options;
  options.period_s = 1.2;
  const Comparison a = CompareTrajectories(from_c3d, Simulated(1.0), options);
  const Comparison b = CompareTrajectories(from_csv, Simulated(1.0), options);
  EXPECT_NEAR(a.time_lag_s, kTrueLag, 0.01);
  // float32 millimetres against 4-decimal text: equal to well under a micrometre.
  EXPECT_NEAR(a.time_lag_s, b.time_lag_s, 1e-6);
  EXPECT_NEAR(a.rmse_m, b.rmse_m, 1e-7);
  EXPECT_NEAR(a.distance_ratio, b.distance_ratio, 1e-6);
  EXPECT_EQ(a.gaps, b.gaps);
}

TEST(CompareTest, DistanceRatioIsTheTravelScale) {
  Eigen::Matrix3d rotation;
  const MocapData measured = Measured(0.35, &rotation);
  CompareOptions options;
  options.period_s = 1.2;
  const Comparison c = CompareTrajectories(measured, Simulated(1.0), options);
  EXPECT_NEAR(c.distance_ratio, 0.35, 0.02);
  EXPECT_NEAR(c.measured_per_cycle_m / c.simulated_per_cycle_m, c.distance_ratio, 1e-12);
}

TEST(CompareTest, MarkersAreMatchedByMapNameOrOrder) {
  Eigen::Matrix3d rotation;
  MocapData measured = Measured(1.0, &rotation);
  const MocapData sim = Simulated(1.0);
  EXPECT_EQ(MatchMarkers(measured, sim, {}).size(), 6u);
  for (std::string& label : measured.labels) label = "unnamed" + label.substr(7);
  const auto by_order = MatchMarkers(measured, sim, {});
  ASSERT_EQ(by_order.size(), 6u);
  EXPECT_EQ(by_order[2], std::make_pair(2, 2));
  try {
    MatchMarkers(measured, sim, {{"elbow", "M1"}});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "marker map: the measured log has no marker 'elbow'");
  }
}

TEST(CompareTest, RigidRegistrationIsExactWithoutNoise) {
  std::vector<Eigen::Vector3d> a, b;
  const Eigen::Matrix3d r = Eigen::AngleAxisd(1.1, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  for (int i = 0; i < 5; ++i) {
    a.push_back(Eigen::Vector3d(i, i * i, std::sin(i)));
    b.push_back(r * a.back() + Eigen::Vector3d(1, 2, 3));
  }
  Eigen::Matrix3d fitted;
  Eigen::Vector3d t;
  RigidRegistration(a, b, &fitted, &t);
  EXPECT_LT((fitted - r).norm(), 1e-12);
  EXPECT_LT((t - Eigen::Vector3d(1, 2, 3)).norm(), 1e-12);
  EXPECT_NEAR(fitted.determinant(), 1.0, 1e-12);
}

}  // namespace
}  // namespace softlab
