// Ring-down fits against damped oscillations of known damping ratio and frequency.

#include "softlab/calib/ringdown_fit.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "softlab/core/error.h"

namespace softlab {
namespace {

constexpr double kRatioTolerance = 0.03;      // damping ratio, relative, with 1% noise
constexpr double kFrequencyTolerance = 0.005; // natural frequency, relative

TEST(RingdownFitTest, RecoversDampingRatioAndFrequency) {
  for (const double zeta : {0.02, 0.1, 0.3}) {
    const double omega = 2 * M_PI * 9.0, omega_d = omega * std::sqrt(1 - zeta * zeta);
    std::mt19937 random(3);
    std::normal_distribution<double> noise(0.0, 0.01 * 0.004);
    std::vector<double> t, x;
    for (int i = 0; i < 400; ++i) {
      t.push_back(i * 0.002);
      x.push_back(0.204 + 0.004 * std::exp(-zeta * omega * t.back()) * std::cos(omega_d * t.back() + 0.3) +
                  noise(random));
    }
    const RingdownFit fit = FitRingdown(t, x);
    EXPECT_NEAR(fit.damping_ratio / zeta, 1.0, kRatioTolerance) << fit.fit.BriefReport();
    EXPECT_NEAR(fit.natural_frequency_hz / 9.0, 1.0, kFrequencyTolerance) << fit.fit.BriefReport();
    EXPECT_NEAR(fit.damping_time_s, 2 * zeta / omega, 2 * kRatioTolerance * 2 * zeta / omega);
    EXPECT_GT(fit.damping_ratio_sigma, 0.0);
  }
}

TEST(RingdownFitTest, RefusesDataThatDoNotOscillate) {
  std::vector<double> t, x;
  for (int i = 0; i < 50; ++i) {
    t.push_back(i * 0.01);
    x.push_back(1.0 - std::exp(-t.back()));
  }
  EXPECT_THROW(FitRingdown(t, x), InputError);
  EXPECT_THROW(FitRingdown({0, 1}, {0, 1}), InputError);
}

}  // namespace
}  // namespace softlab
