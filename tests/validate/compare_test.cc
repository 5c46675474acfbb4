// Known answers for the comparison: a trajectory moved by a known rotation,
// translation and time offset, with noise and gaps, is registered back; a
// trace whose travel is scaled gives that scale as the distance ratio.

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <ostream>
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

// A marker set on one stiff plate: no marker ever moves relative to another,
// so the pair distances carry no signal and the lag must come from the motion.
// At rest for 1 s, then a forward surge of 4 mm once every 1.1 s (smooth,
// between pauses) with a 2-degree yaw wobble; 8 s at 100 Hz.
constexpr double kRigidRate = 100.0;
constexpr double kSurgePeriod = 1.1;  // s

Eigen::Isometry3d RigidPose(double t) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  const double moving = std::max(t - 1.0, 0.0);
  const double cycles = std::floor(moving / kSurgePeriod), phase = moving / kSurgePeriod - cycles;
  const double surge = phase < 0.5 ? 0.5 * (1 - std::cos(2 * M_PI * phase)) : 1.0;  // 0 -> 1 in half a cycle
  pose.translation() = Eigen::Vector3d(0.004 * (cycles + surge), 0, 0.03);
  const double yaw = (2 * M_PI / 180) * std::sin(2 * M_PI * moving / kSurgePeriod) * (t > 1.0 ? 1.0 : 0.0);
  pose.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return pose;
}

const Eigen::Vector3d kPlate[5] = {{-0.06, -0.015, 0.0}, {-0.02, 0.02, 0.004}, {0.0, -0.01, 0.008},
                                   {0.03, 0.018, 0.002}, {0.065, -0.012, 0.006}};

// The plate's markers over `duration_s`, recorded `lag_s` late (measured time
// = simulated time + lag), through `lab` (the lab's frame), with Gaussian noise
// (`noise_m` rms in 3D) and dropouts of 5 frames covering `gap_fraction`.
// `wobble_m`: the first marker moves this much along x and back once a
// cycle, the only change of shape.
MocapData RigidLog(double duration_s, double lag_s, const Eigen::Isometry3d& lab, double noise_m,
                   double gap_fraction, unsigned seed, double wobble_m = 0.0) {
  MocapData data;
  data.rate_hz = kRigidRate;
  for (int m = 0; m < 5; ++m) data.labels.push_back("P" + std::to_string(m + 1));
  std::mt19937 random(seed);
  std::normal_distribution<double> noise(0.0, noise_m / std::sqrt(3.0));
  std::uniform_real_distribution<double> uniform(0, 1);
  const int frames = static_cast<int>(std::lround(duration_s * kRigidRate));
  std::vector<int> gap_left(5, 0);
  for (int f = 0; f < frames; ++f) {
    const double t = f / kRigidRate - lag_s;
    const Eigen::Isometry3d pose = RigidPose(t);
    for (int m = 0; m < 5; ++m) {
      if (gap_left[m] == 0 && uniform(random) < gap_fraction / 5) gap_left[m] = 5;
      const Eigen::Vector3d wobble(m == 0 ? wobble_m * std::sin(2 * M_PI * t / kSurgePeriod) : 0.0, 0, 0);
      Eigen::Vector3d p = lab * (pose * (kPlate[m] + wobble));
      if (noise_m > 0) p += Eigen::Vector3d(noise(random), noise(random), noise(random));
      data.positions.push_back(gap_left[m] > 0 ? Eigen::Vector3d::Constant(NAN) : p);
      data.residuals_m.push_back(0);
      gap_left[m] = std::max(gap_left[m] - 1, 0);
    }
  }
  return data;
}

struct RigidCase {
  double lag_s;
  Eigen::Vector3d axis;  // of the lab's rotation
  double noise_m;
  int format;            // 0-2: C3D Intel, DEC, MIPS; 3: Nexus CSV
};

void PrintTo(const RigidCase& k, std::ostream* out) {
  const char* formats[4] = {"C3D Intel", "C3D DEC", "C3D MIPS", "Nexus CSV"};
  *out << "lag " << k.lag_s << " s, axis (" << k.axis.transpose() << "), noise " << k.noise_m << " m, "
       << formats[k.format];
}

class RigidLagTest : public ::testing::TestWithParam<RigidCase> {};

// The lag and the registration of a rigidly moving marker set: within one
// frame, and the RMSE within 20% of the noise (under 0.05 mm without noise).
TEST_P(RigidLagTest, LagIsFoundFromTheMotionAlone) {
  const RigidCase& k = GetParam();
  Eigen::Isometry3d lab = Eigen::Isometry3d::Identity();
  lab.linear() = Eigen::AngleAxisd(0.6, k.axis.normalized()).toRotationMatrix();
  lab.translation() = Eigen::Vector3d(0.3, -0.7, 0.1);
  const MocapData simulated = RigidLog(8.0, 0.0, Eigen::Isometry3d::Identity(), 0.0, 0.0, 1);
  const MocapData recorded = RigidLog(9.0, k.lag_s, lab, k.noise_m, 0.05, 7);
  const C3dProcessor processors[3] = {C3dProcessor::kIntel, C3dProcessor::kDec, C3dProcessor::kMips};
  const MocapData measured = k.format < 3 ? ParseC3d(C3dBytes(recorded, {processors[k.format], true, "mm"}), "log.c3d")
                                          : ParseNexusCsv(NexusCsv(recorded), "log.csv");
  const Comparison c = CompareTrajectories(measured, simulated, CompareOptions());
  EXPECT_NEAR(c.time_lag_s, k.lag_s, 1 / kRigidRate);
  EXPECT_EQ(c.lag_method, "registration");
  EXPECT_TRUE(c.lag_determined) << c.lag_contrast;
  if (k.noise_m > 0) {
    EXPECT_NEAR(c.rmse_m, k.noise_m, 0.2 * k.noise_m);
  } else {
    EXPECT_LT(c.rmse_m, 5e-5);
  }
}

INSTANTIATE_TEST_SUITE_P(
    LagsRotationsNoiseFormats, RigidLagTest,
    ::testing::Values(RigidCase{0.05, {0, 0, 1}, 0.0, 0}, RigidCase{0.37, {0, 0, 1}, 0.0005, 1},
                      RigidCase{0.37, {1, 0, 0}, 0.0005, 2}, RigidCase{0.8, {0, 1, 0}, 0.001, 3},
                      RigidCase{1.5, {1, 1, 1}, 0.001, 0}, RigidCase{1.23, {0, 1, 0}, 0.0002, 1},
                      RigidCase{0.05, {1, 0, 0}, 0.001, 3}, RigidCase{1.5, {0, 0, 1}, 0.0005, 2}));

// The log that made the shape signal fail: a gait 0.37 s late, rotated 30
// degrees about the vertical and tilted 2 degrees, 0.5 mm noise, 3% gaps, a
// forward surge of 4 mm each cycle, and marker spacing that varies by 0.01 mm
// only. The shape signal correlates with noise; the registration finds the lag.
TEST(CompareTest, ALagHiddenFromTheShapeSignalIsFoundByRegistration) {
  Eigen::Isometry3d lab = Eigen::Isometry3d::Identity();
  lab.linear() = (Eigen::AngleAxisd(M_PI / 6, Eigen::Vector3d::UnitZ()) *
                  Eigen::AngleAxisd(2 * M_PI / 180, Eigen::Vector3d::UnitX())).toRotationMatrix();
  const MocapData simulated = RigidLog(8.0, 0.0, Eigen::Isometry3d::Identity(), 0.0, 0.0, 1, 1e-5);
  const MocapData measured = RigidLog(9.0, 0.37, lab, 0.0005, 0.03, 11, 1e-5);
  CompareOptions options;
  options.period_s = kSurgePeriod;
  const Comparison c = CompareTrajectories(ParseNexusCsv(NexusCsv(measured), "log.csv"), simulated, options);
  EXPECT_EQ(c.lag_method, "registration");
  EXPECT_NEAR(c.time_lag_s, 0.37, 1 / kRigidRate);
  EXPECT_NEAR(c.rmse_m, 0.0005, 0.0001);
  EXPECT_TRUE(c.lag_determined);
}

// A log of markers that never move: no shift fits better than another, and
// the comparison says so instead of reporting a lag as if known.
TEST(CompareTest, ALagThatNothingDeterminesIsReportedAsSuch) {
  MocapData still = RigidLog(4.0, 0.0, Eigen::Isometry3d::Identity(), 0.0005, 0.0, 3);
  MocapData simulated = RigidLog(4.0, 0.0, Eigen::Isometry3d::Identity(), 0.0, 0.0, 1);
  for (MocapData* data : {&still, &simulated}) {
    // Before the surge starts at 1 s: frames 0-99 repeated.
    for (int f = 100; f < data->num_frames(); ++f) {
      for (int m = 0; m < data->num_markers(); ++m) data->at(f, m) = data->at(f % 100, m);
    }
  }
  const Comparison c = CompareTrajectories(still, simulated, CompareOptions());
  EXPECT_FALSE(c.lag_determined);
  EXPECT_LT(c.lag_contrast, kMinLagContrast);
  const Json metrics = ComparisonJson(c, CompareOptions());
  EXPECT_FALSE(metrics["lag_determined"].get<bool>());
  EXPECT_TRUE(metrics.contains("lag_contrast"));
}

// The deforming robot that travels a third of the simulated distance (as real
// robots do): no rigid motion fits the travel at any lag, while its shape
// signal is untouched and the sharper, and is kept.
TEST(CompareTest, TheShapeSignalIsKeptWhereItIsSharper) {
  Eigen::Matrix3d rotation;
  CompareOptions options;
  options.period_s = 1.2;
  const Comparison c = CompareTrajectories(Measured(0.35, &rotation), Simulated(1.0), options);
  EXPECT_EQ(c.lag_method, "shape");
  EXPECT_TRUE(c.lag_determined);
  EXPECT_GT(c.lag_contrast, 0.5);
  EXPECT_NEAR(c.time_lag_s, kTrueLag, 0.01);
}

// Spearman's rho by hand: a monotone map keeps it at 1, a reversal makes it
// -1, and ties take their mean rank (b's two 7s share ranks 3 and 4).
TEST(CompareTest, RankCorrelationIsSpearmansRho) {
  const std::vector<double> a{1, 2, 3, 4, 5};
  std::vector<double> cubed, reversed;
  for (double v : a) {
    cubed.push_back(v * v * v);
    reversed.push_back(-v);
  }
  EXPECT_DOUBLE_EQ(RankCorrelation(a, cubed), 1.0);
  EXPECT_DOUBLE_EQ(RankCorrelation(a, reversed), -1.0);
  // Ranks of b: 1, 2, 3.5, 5, 3.5; rho = 8 / sqrt(10 x 9.5).
  EXPECT_NEAR(RankCorrelation(a, {5, 6, 7, 8, 7}), 8 / std::sqrt(95.0), 1e-12);
  EXPECT_TRUE(std::isnan(RankCorrelation(a, {2, 2, 2, 2, 2})));
  EXPECT_TRUE(std::isnan(RankCorrelation({1, 2}, {1, 2})));
}

}  // namespace
}  // namespace softlab
