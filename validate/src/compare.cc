#include "softlab/validate/compare.h"

#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>

#include "softlab/core/error.h"
#include "softlab/core/io.h"

namespace softlab {
namespace {

std::string WithoutSubject(const std::string& label) {
  const size_t colon = label.rfind(':');
  return colon == std::string::npos ? label : label.substr(colon + 1);
}

// Position of marker m at time t (s from the first frame), linear between
// frames; NaN past the ends or when either neighbouring frame is a gap (gaps
// are never bridged).
Eigen::Vector3d Sample(const MocapData& data, int marker, double t) {
  const double x = t * data.rate_hz;
  const int i = static_cast<int>(std::floor(x));
  if (i < 0 || i >= data.num_frames()) return Eigen::Vector3d::Constant(NAN);
  const double w = x - i;
  if (i + 1 >= data.num_frames()) return w < 1e-9 ? data.at(i, marker) : Eigen::Vector3d::Constant(NAN);
  if (data.gap(i, marker) || data.gap(i + 1, marker)) return Eigen::Vector3d::Constant(NAN);
  return (1 - w) * data.at(i, marker) + w * data.at(i + 1, marker);
}

bool Finite(const Eigen::Vector3d& p) { return std::isfinite(p.x()) && std::isfinite(p.y()) && std::isfinite(p.z()); }

double Pearson(const std::vector<double>& a, const std::vector<double>& b) {
  const size_t n = a.size();
  if (n < 2) return NAN;
  double ma = 0, mb = 0;
  for (size_t i = 0; i < n; ++i) {
    ma += a[i];
    mb += b[i];
  }
  ma /= n;
  mb /= n;
  double sab = 0, saa = 0, sbb = 0;
  for (size_t i = 0; i < n; ++i) {
    sab += (a[i] - ma) * (b[i] - mb);
    saa += (a[i] - ma) * (a[i] - ma);
    sbb += (b[i] - mb) * (b[i] - mb);
  }
  return saa > 0 && sbb > 0 ? sab / std::sqrt(saa * sbb) : NAN;
}

// Rigid-motion-invariant signals for the lag: the distances between marker
// pairs over time, each made zero-mean and unit-variance (gaps stay NaN).
std::vector<std::vector<double>> ShapeSignals(const MocapData& data, const std::vector<int>& markers,
                                              const std::vector<double>& times) {
  std::vector<std::vector<double>> signals;
  for (size_t a = 0; a < markers.size(); ++a) {
    for (size_t b = a + 1; b < markers.size(); ++b) {
      std::vector<double> s;
      for (double t : times) {
        const Eigen::Vector3d pa = Sample(data, markers[a], t), pb = Sample(data, markers[b], t);
        s.push_back(Finite(pa) && Finite(pb) ? (pa - pb).norm() : NAN);
      }
      double mean = 0, count = 0;
      for (double v : s) {
        if (std::isfinite(v)) {
          mean += v;
          ++count;
        }
      }
      if (count < 2) continue;
      mean /= count;
      double var = 0;
      for (double v : s) {
        if (std::isfinite(v)) var += (v - mean) * (v - mean);
      }
      const double sd = std::sqrt(var / count);
      if (!(sd > 1e-12)) continue;
      for (double& v : s) v = (v - mean) / sd;
      signals.push_back(s);
    }
  }
  return signals;
}

}  // namespace

std::vector<std::pair<int, int>> MatchMarkers(const MocapData& measured, const MocapData& simulated,
                                              const std::map<std::string, std::string>& marker_map) {
  std::vector<std::pair<int, int>> pairs;
  auto find = [](const MocapData& data, const std::string& label, bool strip) {
    for (int i = 0; i < data.num_markers(); ++i) {
      if ((strip ? WithoutSubject(data.labels[i]) : data.labels[i]) == label) return i;
    }
    return -1;
  };
  if (!marker_map.empty()) {
    for (const auto& [measured_label, simulated_label] : marker_map) {
      int m = find(measured, measured_label, false);
      if (m < 0) m = find(measured, WithoutSubject(measured_label), true);
      const int s = find(simulated, simulated_label, false);
      if (m < 0) throw InputError("marker map: the measured log has no marker '" + measured_label + "'");
      if (s < 0) throw InputError("marker map: the simulated trace has no marker '" + simulated_label + "'");
      pairs.emplace_back(m, s);
    }
    return pairs;
  }
  for (int s = 0; s < simulated.num_markers(); ++s) {
    const int m = find(measured, WithoutSubject(simulated.labels[s]), true);
    if (m >= 0) pairs.emplace_back(m, s);
  }
  if (!pairs.empty()) return pairs;
  if (measured.num_markers() != simulated.num_markers()) {
    throw InputError("no marker names match, and the measured log has " + std::to_string(measured.num_markers()) +
                     " markers, the simulated trace " + std::to_string(simulated.num_markers()) +
                     ": give a map file (--map)");
  }
  for (int i = 0; i < simulated.num_markers(); ++i) pairs.emplace_back(i, i);
  return pairs;
}

void RigidRegistration(const std::vector<Eigen::Vector3d>& a, const std::vector<Eigen::Vector3d>& b,
                       Eigen::Matrix3d* rotation, Eigen::Vector3d* translation) {
  const size_t n = a.size();
  Eigen::Vector3d ma = Eigen::Vector3d::Zero(), mb = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < n; ++i) {
    ma += a[i];
    mb += b[i];
  }
  ma /= n;
  mb /= n;
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  for (size_t i = 0; i < n; ++i) covariance += (b[i] - mb) * (a[i] - ma).transpose();
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(covariance, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d s = Eigen::Matrix3d::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0) s(2, 2) = -1;  // no reflection
  *rotation = svd.matrixU() * s * svd.matrixV().transpose();
  *translation = mb - *rotation * ma;
}

Comparison CompareTrajectories(const MocapData& measured, const MocapData& simulated, const CompareOptions& options) {
  const std::vector<std::pair<int, int>> pairs = MatchMarkers(measured, simulated, options.marker_map);
  if (pairs.size() < 3) {
    throw InputError("only " + std::to_string(pairs.size()) + " markers match; a rigid registration needs 3");
  }
  if (simulated.num_frames() < 2 || measured.num_frames() < 2) throw InputError("a trial needs at least two frames");
  Comparison c;
  // The common time base: the simulated trace's samples.
  const double dt = 1 / simulated.rate_hz;
  std::vector<double> sim_times;
  for (int f = 0; f < simulated.num_frames(); ++f) sim_times.push_back(f * dt);

  // 1. Lag: cross-correlate the shape signals (pair distances) over lags within the bound.
  std::vector<int> measured_markers, simulated_markers;
  for (const auto& [m, s] : pairs) {
    measured_markers.push_back(m);
    simulated_markers.push_back(s);
  }
  const double bound = options.max_lag_s >= 0 ? options.max_lag_s : (options.period_s > 0 ? options.period_s : 2.0);
  const int max_shift = static_cast<int>(std::floor(bound / dt));
  const std::vector<std::vector<double>> sim_signals = ShapeSignals(simulated, simulated_markers, sim_times);
  const double measured_duration = (measured.num_frames() - 1) / measured.rate_hz;
  std::vector<double> measured_times;
  for (double t = 0; t <= measured_duration + 1e-12; t += dt) measured_times.push_back(t);
  const std::vector<std::vector<double>> measured_signals = ShapeSignals(measured, measured_markers, measured_times);
  std::vector<double> score(2 * max_shift + 1, -INFINITY);
  if (!sim_signals.empty() && sim_signals.size() == measured_signals.size()) {
    for (int shift = -max_shift; shift <= max_shift; ++shift) {
      double sum = 0;
      long count = 0;
      for (size_t k = 0; k < sim_signals.size(); ++k) {
        for (size_t i = 0; i < sim_times.size(); ++i) {
          const long j = static_cast<long>(i) + shift;
          if (j < 0 || j >= static_cast<long>(measured_times.size())) continue;
          const double a = sim_signals[k][i], b = measured_signals[k][j];
          if (std::isfinite(a) && std::isfinite(b)) {
            sum += a * b;
            ++count;
          }
        }
      }
      // Require half the trace to overlap, so the edges do not win on a few samples.
      if (count >= static_cast<long>(sim_signals.size() * sim_times.size() / 2)) score[shift + max_shift] = sum / count;
    }
  }
  int best = max_shift;  // zero lag when nothing correlates
  for (int i = 0; i < static_cast<int>(score.size()); ++i) {
    if (score[i] > score[best]) best = i;
  }
  double shift = best - max_shift;
  if (best > 0 && best + 1 < static_cast<int>(score.size()) && std::isfinite(score[best - 1]) &&
      std::isfinite(score[best + 1])) {
    // Sub-sample peak of the parabola through the three best scores.
    const double l = score[best - 1], m = score[best], r = score[best + 1];
    const double denominator = l - 2 * m + r;
    if (denominator < 0) shift += 0.5 * (l - r) / denominator;
  }
  c.time_lag_s = shift * dt;
  c.lag_phase = options.period_s > 0 ? c.time_lag_s / options.period_s : NAN;

  // 2. The common window: simulated samples whose lagged measured time exists.
  std::vector<double> window;
  for (double t : sim_times) {
    const double tm = t + c.time_lag_s;
    if (tm >= 0 && tm <= measured_duration) window.push_back(t);
  }
  if (window.size() < 2) throw InputError("the measured and simulated trials do not overlap once aligned");
  c.window_s = window.back() - window.front();
  c.samples = static_cast<int>(window.size());

  // 3. Rigid registration, measured -> simulated, on every non-gapped pair.
  std::vector<Eigen::Vector3d> from, to;
  for (double t : window) {
    if (options.register_first && t - window.front() > options.first_window_s) break;
    for (const auto& [m, s] : pairs) {
      const Eigen::Vector3d pm = Sample(measured, m, t + c.time_lag_s);
      const Eigen::Vector3d ps = Sample(simulated, s, t);
      if (Finite(pm) && Finite(ps)) {
        from.push_back(pm);
        to.push_back(ps);
      }
    }
  }
  if (from.size() < 3) throw InputError("fewer than 3 marker samples without gaps to register");
  RigidRegistration(from, to, &c.rotation, &c.translation);

  // 4. Errors, correlations, centroid travel.
  double sum_squares = 0;
  long count = 0;
  for (const auto& [m, s] : pairs) {
    MarkerComparison mc;
    mc.measured = measured.labels[m];
    mc.simulated = simulated.labels[s];
    std::vector<double> sx, sy, mx, my;
    double squares = 0;
    long n = 0;
    for (double t : window) {
      const Eigen::Vector3d pm = Sample(measured, m, t + c.time_lag_s);
      const Eigen::Vector3d ps = Sample(simulated, s, t);
      if (!Finite(pm)) {
        ++mc.gaps;
        continue;
      }
      if (!Finite(ps)) continue;
      const Eigen::Vector3d aligned = c.rotation * pm + c.translation;
      const double e = (aligned - ps).norm();
      squares += e * e;
      ++n;
      mc.max_error_m = std::max(mc.max_error_m, e);
      sx.push_back(ps.x());
      sy.push_back(ps.y());
      mx.push_back(aligned.x());
      my.push_back(aligned.y());
    }
    mc.rmse_m = n > 0 ? std::sqrt(squares / n) : NAN;
    mc.r_x = Pearson(mx, sx);
    mc.r_y = Pearson(my, sy);
    sum_squares += squares;
    count += n;
    c.max_error_m = std::max(c.max_error_m, mc.max_error_m);
    c.gaps += mc.gaps;
    c.markers.push_back(mc);
  }
  c.rmse_m = count > 0 ? std::sqrt(sum_squares / count) : NAN;
  // Centroids over the matched markers, on frames where all of them are seen.
  for (double t : window) {
    Eigen::Vector3d sim = Eigen::Vector3d::Zero(), meas = Eigen::Vector3d::Zero();
    bool complete = true;
    double error = 0;
    int seen = 0;
    for (const auto& [m, s] : pairs) {
      const Eigen::Vector3d pm = Sample(measured, m, t + c.time_lag_s);
      const Eigen::Vector3d ps = Sample(simulated, s, t);
      sim += ps;
      if (Finite(pm)) {
        const Eigen::Vector3d aligned = c.rotation * pm + c.translation;
        meas += aligned;
        if (Finite(ps)) {
          error += (aligned - ps).norm();
          ++seen;
        }
      } else {
        complete = false;
      }
    }
    c.time_s.push_back(t);
    c.simulated_centroid.push_back(sim / pairs.size());
    c.measured_centroid.push_back(complete ? Eigen::Vector3d(meas / pairs.size()) : Eigen::Vector3d::Constant(NAN));
    c.error_m.push_back(seen > 0 ? error / seen : NAN);
  }
  auto travel = [](const std::vector<Eigen::Vector3d>& path) {
    int first = -1, last = -1;
    for (int i = 0; i < static_cast<int>(path.size()); ++i) {
      if (!Finite(path[i])) continue;
      if (first < 0) first = i;
      last = i;
    }
    return first < 0 ? NAN : (path[last] - path[first]).head<2>().norm();
  };
  c.simulated_distance_m = travel(c.simulated_centroid);
  c.measured_distance_m = travel(c.measured_centroid);
  c.distance_ratio = c.simulated_distance_m > 0 ? c.measured_distance_m / c.simulated_distance_m : NAN;
  const double cycles = options.period_s > 0 ? c.window_s / options.period_s : NAN;
  c.measured_per_cycle_m = c.measured_distance_m / cycles;
  c.simulated_per_cycle_m = c.simulated_distance_m / cycles;
  return c;
}

Json ComparisonJson(const Comparison& c, const CompareOptions& options) {
  auto number = [](double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); };
  Json markers = Json::array();
  for (const MarkerComparison& m : c.markers) {
    markers.push_back({{"measured", m.measured}, {"simulated", m.simulated}, {"rmse_m", number(m.rmse_m)},
                       {"max_error_m", number(m.max_error_m)}, {"r_x", number(m.r_x)}, {"r_y", number(m.r_y)},
                       {"gaps", m.gaps}});
  }
  Json rotation = Json::array();
  for (int i = 0; i < 3; ++i) rotation.push_back({c.rotation(i, 0), c.rotation(i, 1), c.rotation(i, 2)});
  return {{"format", "softlab.metrics/1"},
          {"time_lag_s", c.time_lag_s},
          {"lag_phase", number(c.lag_phase)},
          {"period_s", options.period_s > 0 ? Json(options.period_s) : Json(nullptr)},
          {"rmse_m", number(c.rmse_m)},
          {"max_error_m", number(c.max_error_m)},
          {"measured_distance_m", number(c.measured_distance_m)},
          {"simulated_distance_m", number(c.simulated_distance_m)},
          {"distance_ratio", number(c.distance_ratio)},
          {"measured_distance_per_cycle_m", number(c.measured_per_cycle_m)},
          {"simulated_distance_per_cycle_m", number(c.simulated_per_cycle_m)},
          {"window_s", c.window_s},
          {"samples", c.samples},
          {"gaps", c.gaps},
          {"registration", options.register_first ? "first" : "whole"},
          {"rotation", rotation},
          {"translation_m", {c.translation.x(), c.translation.y(), c.translation.z()}},
          {"markers", markers}};
}

}  // namespace softlab
