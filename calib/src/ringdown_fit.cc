#include "softlab/calib/ringdown_fit.h"

#include <ceres/ceres.h>

#include <algorithm>
#include <cmath>

#include "fit_statistics.h"
#include "softlab/core/error.h"

namespace softlab {
namespace {

struct RingdownResidual {
  double t, x;
  template <typename T>
  bool operator()(const T* const p, T* residual) const {
    // p = rest, amplitude, zeta, omega_n, phase
    const T zeta = p[2], omega = p[3];
    const T omega_d = omega * sqrt(T(1.0) - zeta * zeta);
    residual[0] = p[0] + p[1] * exp(-zeta * omega * T(t)) * cos(omega_d * T(t) + p[4]) - T(x);
    return true;
  }
};

}  // namespace

RingdownFit FitRingdown(const std::vector<double>& time_s, const std::vector<double>& position_m) {
  const size_t n = std::min(time_s.size(), position_m.size());
  if (n < 8) throw InputError("ring-down fit: " + std::to_string(n) + " samples (at least 8 needed)");
  // First guess: rest = last value; frequency from crossings of it; decay from the envelope.
  const double rest = position_m[n - 1];
  std::vector<double> crossings;
  for (size_t i = 1; i < n; ++i) {
    const double a = position_m[i - 1] - rest, b = position_m[i] - rest;
    if (a * b < 0) crossings.push_back(time_s[i - 1] + (time_s[i] - time_s[i - 1]) * a / (a - b));
  }
  if (crossings.size() < 2) throw InputError("ring-down fit: the data do not oscillate about their final value");
  const double half_period = (crossings.back() - crossings.front()) / (crossings.size() - 1);
  const double omega0 = M_PI / half_period;
  const double amplitude0 = position_m[0] - rest;
  double zeta0 = 0.05;
  // Decay of |x - rest| between the first and the last half-period peaks.
  double first_peak = 0, last_peak = 0;
  for (size_t i = 0; i < n; ++i) {
    if (time_s[i] <= crossings.front()) first_peak = std::max(first_peak, std::abs(position_m[i] - rest));
    if (time_s[i] >= crossings[crossings.size() - 2] && time_s[i] <= crossings.back()) {
      last_peak = std::max(last_peak, std::abs(position_m[i] - rest));
    }
  }
  const double span = crossings.back() - time_s[0];
  if (first_peak > 0 && last_peak > 0 && span > 0 && last_peak < first_peak) {
    zeta0 = std::min(0.9, std::log(first_peak / last_peak) / (omega0 * span));
  }
  std::vector<double> p = {rest, amplitude0, zeta0, omega0, 0.0};

  ceres::Problem problem;
  for (size_t i = 0; i < n; ++i) {
    problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<RingdownResidual, 1, 5>(new RingdownResidual{time_s[i], position_m[i]}), nullptr,
        p.data());
  }
  problem.SetParameterLowerBound(p.data(), 2, 0.0);
  problem.SetParameterUpperBound(p.data(), 2, 0.999);
  problem.SetParameterLowerBound(p.data(), 3, 1e-6);
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  options.max_num_iterations = 200;
  options.function_tolerance = 1e-15;
  options.parameter_tolerance = 1e-12;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);

  RingdownFit out;
  FitSummary& fit = out.fit;
  fit.names = {"rest_m", "amplitude_m", "zeta", "omega_n_rad_s", "phase_rad"};
  fit.values = p;
  fit.points = static_cast<int>(n);
  fit.converged = summary.termination_type == ceres::CONVERGENCE;
  fit.termination = std::string(ceres::TerminationTypeToString(summary.termination_type)) + ": " + summary.message;
  fit.rmse = std::sqrt(2.0 * summary.final_cost / n);
  double mean = 0, ss = 0;
  for (size_t i = 0; i < n; ++i) mean += position_m[i] / n;
  for (size_t i = 0; i < n; ++i) ss += (position_m[i] - mean) * (position_m[i] - mean);
  fit.r2 = ss > 0 ? 1.0 - 2.0 * summary.final_cost / ss : 0.0;
  SetUncertainties(ScaledCovariance(&problem, p.data(), 5, summary.final_cost, static_cast<int>(n)), 5, &fit);
  out.damping_ratio = p[2];
  out.damping_ratio_sigma = fit.sigmas[2];
  out.natural_frequency_hz = p[3] / (2 * M_PI);
  out.natural_frequency_sigma_hz = fit.sigmas[3] / (2 * M_PI);
  out.damping_time_s = 2.0 * p[2] / p[3];
  return out;
}

}  // namespace softlab
