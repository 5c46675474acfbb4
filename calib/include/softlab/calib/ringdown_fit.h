#pragma once
// Ring-down: the free oscillation of a sheet (or any specimen) after release,
// x(t) = x_inf + A exp(-zeta omega_n t) cos(omega_d t + phi), omega_d =
// omega_n sqrt(1 - zeta^2), fitted with Ceres (automatic derivatives). Gives
// the damping ratio and natural frequency, and the stiffness-proportional
// damping time 2 zeta / omega_n that `softlab stretch --damping` takes for a
// mode at omega_n.

#include <vector>

#include "softlab/calib/tensile_fit.h"

namespace softlab {

struct RingdownFit {
  FitSummary fit;                 // names: rest_m, amplitude_m, zeta, omega_n_rad_s, phase_rad
  double damping_ratio{0.0};
  double damping_ratio_sigma{0.0};
  double natural_frequency_hz{0.0};
  double natural_frequency_sigma_hz{0.0};
  double damping_time_s{0.0};     // 2 zeta / omega_n
};

/// Fits samples (time in s, position in m). The first guess comes from the
/// zero crossings about the last value (frequency) and the decay of the peaks.
/// Throws InputError with fewer than 8 samples or no oscillation to fit.
RingdownFit FitRingdown(const std::vector<double>& time_s, const std::vector<double>& position_m);

}  // namespace softlab
