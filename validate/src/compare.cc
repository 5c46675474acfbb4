#include "softlab/validate/compare.h"

#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>

#include "softlab/core/error.h"
#include "softlab/core/io.h"

namespace softlab {
namespace {

// The rigid registration's lag scan uses at most this many simulated samples
// per shift (every k-th), then all of them around the best shift.
constexpr int kLagScanSamples = 1000;

std::string WithoutSubject(const std::string& label) {
  const size_t colon = label.rfind(':');
  return colon == std::string::npos ? label : label.substr(colon + 1);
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

// Ranks 1..n of the values, ties at their mean rank.
std::vector<double> Ranks(const std::vector<double>& values) {
  std::vector<int> order(values.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return values[a] < values[b]; });
  std::vector<double> ranks(values.size());
  for (size_t first = 0; first < order.size();) {
    size_t last = first;
    while (last + 1 < order.size() && values[order[last + 1]] == values[order[first]]) ++last;
    for (size_t i = first; i <= last; ++i) ranks[order[i]] = 0.5 * static_cast<double>(first + last) + 1;
    first = last + 1;
  }
  return ranks;
}

// Rigid-motion-invariant signals for the lag: the distances between marker
// pairs over time, each made zero-mean and unit-variance (gaps stay NaN);
// one per pair in order, empty for a pair whose distance does not change.
std::vector<std::vector<double>> ShapeSignals(const MocapData& data, const std::vector<int>& markers,
                                              const std::vector<double>& times) {
  std::vector<std::vector<double>> signals;
  for (size_t a = 0; a < markers.size(); ++a) {
    for (size_t b = a + 1; b < markers.size(); ++b) {
      std::vector<double> s;
      for (double t : times) {
        const Eigen::Vector3d pa = SampleMarker(data, markers[a], t), pb = SampleMarker(data, markers[b], t);
        s.push_back(Finite(pa) && Finite(pb) ? (pa - pb).norm() : NAN);
      }
      double mean = 0, count = 0;
      for (double v : s) {
        if (std::isfinite(v)) {
          mean += v;
          ++count;
        }
      }
      if (count < 2) {
        signals.emplace_back();
        continue;
      }
      mean /= count;
      double var = 0;
      for (double v : s) {
        if (std::isfinite(v)) var += (v - mean) * (v - mean);
      }
      const double sd = std::sqrt(var / count);
      if (!(sd > 1e-12)) {
        signals.emplace_back();
        continue;
      }
      for (double& v : s) v = (v - mean) / sd;
      signals.push_back(s);
    }
  }
  return signals;
}

// A score per shift of the measured against the simulated samples (larger
// is better; -inf where too little overlaps), and what it says about the lag.
struct LagScan {
  std::vector<double> score;
  int best{-1};       // index of the best score
  int next{-1};       // index of the best score outside the best one's peak
};

// The best shift and the next best outside its peak: from the best, the peak
// runs outward while the score keeps falling; the next best is the highest
// score beyond it (or, when the peak spans every shift, the lowest score).
void FindPeaks(LagScan* scan) {
  const int n = static_cast<int>(scan->score.size());
  scan->best = scan->next = -1;
  for (int i = 0; i < n; ++i) {
    if (std::isfinite(scan->score[i]) && (scan->best < 0 || scan->score[i] > scan->score[scan->best])) scan->best = i;
  }
  if (scan->best < 0) return;
  int low = scan->best, high = scan->best;
  while (low > 0 && std::isfinite(scan->score[low - 1]) && scan->score[low - 1] <= scan->score[low]) --low;
  while (high + 1 < n && std::isfinite(scan->score[high + 1]) && scan->score[high + 1] <= scan->score[high]) ++high;
  for (int i = 0; i < n; ++i) {
    if (i >= low && i <= high) continue;
    if (std::isfinite(scan->score[i]) && (scan->next < 0 || scan->score[i] > scan->score[scan->next])) scan->next = i;
  }
  if (scan->next >= 0) return;
  for (int i = low; i <= high; ++i) {
    if (i != scan->best && (scan->next < 0 || scan->score[i] < scan->score[scan->next])) scan->next = i;
  }
}

// Sub-sample offset of the peak of the parabola through three scores.
double ParabolaOffset(double left, double middle, double right) {
  const double denominator = left - 2 * middle + right;
  return std::isfinite(denominator) && denominator < 0 ? 0.5 * (left - right) / denominator : 0.0;
}

// Positions of the matched markers on a time base (NaN where gapped), by sample then marker.
std::vector<Eigen::Vector3d> Samples(const MocapData& data, const std::vector<int>& markers,
                                     const std::vector<double>& times) {
  std::vector<Eigen::Vector3d> samples;
  samples.reserve(times.size() * markers.size());
  for (double t : times) {
    for (int m : markers) samples.push_back(SampleMarker(data, m, t));
  }
  return samples;
}

// The RMS distance left after the best rigid motion of the measured samples
// j = i + shift onto the simulated samples i (every `stride`-th), over the
// markers seen in both: Umeyama's residual from the sums, in one pass.
// Infinite when fewer than half the simulated samples overlap.
double RegistrationResidual(const std::vector<Eigen::Vector3d>& simulated, const std::vector<Eigen::Vector3d>& measured,
                            int markers, int shift, int stride) {
  const long sim_count = static_cast<long>(simulated.size()) / markers;
  const long measured_count = static_cast<long>(measured.size()) / markers;
  Eigen::Vector3d sum_a = Eigen::Vector3d::Zero(), sum_b = Eigen::Vector3d::Zero();
  Eigen::Matrix3d cross = Eigen::Matrix3d::Zero();
  double squares = 0;
  long n = 0, overlap = 0, considered = 0;
  for (long i = 0; i < sim_count; i += stride) {
    ++considered;
    const long j = i + shift;
    if (j < 0 || j >= measured_count) continue;
    ++overlap;
    for (int k = 0; k < markers; ++k) {
      const Eigen::Vector3d& a = measured[j * markers + k];
      const Eigen::Vector3d& b = simulated[i * markers + k];
      if (!Finite(a) || !Finite(b)) continue;
      sum_a += a;
      sum_b += b;
      cross += b * a.transpose();
      squares += a.squaredNorm() + b.squaredNorm();
      ++n;
    }
  }
  if (2 * overlap < considered || n < 3) return INFINITY;
  const Eigen::Vector3d mean_a = sum_a / n, mean_b = sum_b / n;
  const Eigen::Matrix3d covariance = cross - n * mean_b * mean_a.transpose();
  const double spread = squares - n * (mean_a.squaredNorm() + mean_b.squaredNorm());
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(covariance, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Vector3d sigma = svd.singularValues();
  // A proper rotation: the smallest singular value counts against when U V^T reflects.
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0) sigma[2] = -sigma[2];
  return std::sqrt(std::max(spread - 2 * sigma.sum(), 0.0) / n);
}

}  // namespace

// Position of marker m at time t (s from the first frame), linear between
// frames; NaN past the ends or when either neighbouring frame is a gap (gaps
// are never bridged).
Eigen::Vector3d SampleMarker(const MocapData& data, int marker, double t) {
  const double x = t * data.rate_hz;
  const int i = static_cast<int>(std::floor(x));
  if (i < 0 || i >= data.num_frames()) return Eigen::Vector3d::Constant(NAN);
  const double w = x - i;
  if (i + 1 >= data.num_frames()) return w < 1e-9 ? data.at(i, marker) : Eigen::Vector3d::Constant(NAN);
  if (data.gap(i, marker) || data.gap(i + 1, marker)) return Eigen::Vector3d::Constant(NAN);
  return (1 - w) * data.at(i, marker) + w * data.at(i + 1, marker);
}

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

  // 1. Lag: the better determined of two scans over the shifts within the bound.
  std::vector<int> measured_markers, simulated_markers;
  for (const auto& [m, s] : pairs) {
    measured_markers.push_back(m);
    simulated_markers.push_back(s);
  }
  const double bound = options.max_lag_s >= 0 ? options.max_lag_s : (options.period_s > 0 ? options.period_s : 2.0);
  const int max_shift = static_cast<int>(std::floor(bound / dt));
  const double measured_duration = (measured.num_frames() - 1) / measured.rate_hz;
  std::vector<double> measured_times;
  for (double t = 0; t <= measured_duration + 1e-12; t += dt) measured_times.push_back(t);
  // (a) The shape signals: mean correlation of the marker-pair distances,
  // blind to where the lab's axes point, sharp when the robot's shape changes.
  const std::vector<std::vector<double>> sim_signals = ShapeSignals(simulated, simulated_markers, sim_times);
  const std::vector<std::vector<double>> measured_signals = ShapeSignals(measured, measured_markers, measured_times);
  LagScan shape;
  shape.score.assign(2 * max_shift + 1, -INFINITY);
  // The pairs whose distance changes in both.
  std::vector<size_t> changing;
  for (size_t k = 0; k < sim_signals.size(); ++k) {
    if (!sim_signals[k].empty() && !measured_signals[k].empty()) changing.push_back(k);
  }
  if (!changing.empty()) {
    for (int shift = -max_shift; shift <= max_shift; ++shift) {
      double sum = 0;
      long count = 0;
      for (size_t k : changing) {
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
      if (count >= static_cast<long>(changing.size() * sim_times.size() / 2)) shape.score[shift + max_shift] = sum / count;
    }
  }
  FindPeaks(&shape);
  // (b) The rigid registration: the residual after the best rigid motion at
  // each shift, which the whole body's motion carries even when its shape
  // does not change. Scanned on at most kLagScanSamples samples, refined at all.
  const std::vector<Eigen::Vector3d> sim_samples = Samples(simulated, simulated_markers, sim_times);
  const std::vector<Eigen::Vector3d> measured_samples = Samples(measured, measured_markers, measured_times);
  const int markers = static_cast<int>(pairs.size());
  const int stride = std::max<int>(1, static_cast<int>(sim_times.size() / kLagScanSamples));
  LagScan rigid;
  rigid.score.assign(2 * max_shift + 1, -INFINITY);
  for (int shift = -max_shift; shift <= max_shift; ++shift) {
    rigid.score[shift + max_shift] = -RegistrationResidual(sim_samples, measured_samples, markers, shift, stride);
  }
  if (stride > 1) {
    FindPeaks(&rigid);
    for (int i = std::max(0, rigid.best - stride); rigid.best >= 0 && i <= std::min(2 * max_shift, rigid.best + stride); ++i) {
      rigid.score[i] = -RegistrationResidual(sim_samples, measured_samples, markers, i - max_shift, 1);
    }
  }
  FindPeaks(&rigid);
  // How much better each best fits than its next: the share of the remaining
  // correlation it adds, and the share of the next best's residual power it removes.
  auto contrast = [](const LagScan& scan, bool correlation) {
    if (scan.best < 0) return -1.0;
    if (scan.next < 0) return 1.0;
    const double best = scan.score[scan.best], next = scan.score[scan.next];
    if (correlation) return next < 1 ? (best - next) / (1 - next) : 0.0;
    return next < 0 ? 1 - (best * best) / (next * next) : 0.0;
  };
  const double shape_contrast = contrast(shape, true), rigid_contrast = contrast(rigid, false);
  const bool use_shape = shape.best >= 0 && shape_contrast >= rigid_contrast;
  const LagScan& chosen = use_shape ? shape : rigid;
  double shift = chosen.best >= 0 ? chosen.best - max_shift : 0;  // zero lag when no shift overlaps enough
  if (chosen.best > 0 && chosen.best + 1 < static_cast<int>(chosen.score.size())) {
    const double l = chosen.score[chosen.best - 1], m = chosen.score[chosen.best], r = chosen.score[chosen.best + 1];
    // The correlation peaks like a parabola; the residual's square does.
    shift += use_shape ? ParabolaOffset(l, m, r) : ParabolaOffset(-l * l, -m * m, -r * r);
  }
  c.time_lag_s = shift * dt;
  c.lag_method = chosen.best < 0 ? "none" : use_shape ? "shape" : "registration";
  c.lag_contrast = std::max(use_shape ? shape_contrast : rigid_contrast, 0.0);
  c.lag_next_best_s = chosen.next >= 0 ? (chosen.next - max_shift) * dt : NAN;
  c.lag_determined = c.lag_contrast >= kMinLagContrast;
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
      const Eigen::Vector3d pm = SampleMarker(measured, m, t + c.time_lag_s);
      const Eigen::Vector3d ps = SampleMarker(simulated, s, t);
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
      const Eigen::Vector3d pm = SampleMarker(measured, m, t + c.time_lag_s);
      const Eigen::Vector3d ps = SampleMarker(simulated, s, t);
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
      const Eigen::Vector3d pm = SampleMarker(measured, m, t + c.time_lag_s);
      const Eigen::Vector3d ps = SampleMarker(simulated, s, t);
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

double RankCorrelation(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() != b.size() || a.size() < 3) return NAN;
  return Pearson(Ranks(a), Ranks(b));
}

Json ComparisonJson(const Comparison& c, const CompareOptions& options) {
  const auto number = JsonNumberOrNull;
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
          {"lag_method", c.lag_method},
          {"lag_contrast", c.lag_contrast},
          {"lag_next_best_s", number(c.lag_next_best_s)},
          {"lag_determined", c.lag_determined},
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
