#pragma once
// Measured against simulated trajectories (the paper's Section 2.3): marker
// correspondence, time alignment (by the marker-pair distances' correlation
// or by the residual of a rigid registration at each shift, whichever is
// sharper), rigid registration (Umeyama, no scale), and the sim-to-real
// metrics. Used by `softlab validate`.

#include <Eigen/Core>
#include <map>
#include <string>
#include <vector>

#include "softlab/core/json.h"
#include "softlab/validate/mocap.h"

namespace softlab {

struct CompareOptions {
  double period_s{0.0};        // gait period (s); 0 = unknown
  double max_lag_s{-1.0};      // |lag| bound (s); < 0: one period, or 2 s without a period
  bool register_first{false};  // register on the first `first_window_s` only (else the whole overlap)
  double first_window_s{1.0};
  std::map<std::string, std::string> marker_map;  // measured label -> simulated label (empty: by name, else order)
};

struct MarkerComparison {
  std::string measured;
  std::string simulated;
  double rmse_m{0.0};
  double max_error_m{0.0};
  double r_x{0.0};  // Pearson correlation of x(t), measured (aligned) with simulated
  double r_y{0.0};
  int gaps{0};      // gapped samples of the measured marker in the compared window
};

/// A lag is reported as determined when it fits at least this much better
/// than the next best outside its peak (`Comparison::lag_contrast`).
constexpr double kMinLagContrast = 0.1;

struct Comparison {
  double time_lag_s{0.0};      // measured time = simulated time + lag
  double lag_phase{0.0};       // lag / period (NaN without a period)
  // How the lag was found: "shape" (correlation of the marker-pair
  // distances, blind to the lab's axes) or "registration" (the residual of
  // the best rigid motion at each shift, which sees the whole body's motion),
  // whichever is the sharper; "none" when no shift overlaps half the trace.
  std::string lag_method;
  // 0-1: for "shape", the share of the correlation left by the next best
  // peak that the chosen one adds; for "registration", the share of the next
  // best's residual power the chosen one removes. 1: nothing else fits.
  double lag_contrast{0.0};
  double lag_next_best_s{NAN};  // the next best lag outside the chosen one's peak (NaN: none)
  bool lag_determined{false};   // lag_contrast >= kMinLagContrast
  Eigen::Matrix3d rotation{Eigen::Matrix3d::Identity()};  // measured -> simulated frame
  Eigen::Vector3d translation{Eigen::Vector3d::Zero()};   // (m)
  double rmse_m{0.0};
  double max_error_m{0.0};
  std::vector<MarkerComparison> markers;
  double measured_distance_m{0.0};   // horizontal travel of the markers' centroid over the common window
  double simulated_distance_m{0.0};
  double distance_ratio{0.0};        // measured / simulated
  double measured_per_cycle_m{0.0};  // NaN without a period
  double simulated_per_cycle_m{0.0};
  double window_s{0.0};              // duration compared
  int samples{0};
  int gaps{0};                       // gapped measured marker samples in the window
  // Series for the figures, on the common time base (simulated time, s).
  std::vector<double> time_s;
  std::vector<Eigen::Vector3d> simulated_centroid;
  std::vector<Eigen::Vector3d> measured_centroid;  // aligned; NaN where a marker is gapped
  std::vector<double> error_m;                     // mean marker error per sample; NaN if all gapped
};

/// Pairs measured with simulated markers: the map, else equal names (a Nexus
/// "Subject:" prefix ignored), else by order when the counts agree.
/// Returns (measured index, simulated index) pairs; InputError naming a
/// marker that cannot be matched.
std::vector<std::pair<int, int>> MatchMarkers(const MocapData& measured, const MocapData& simulated,
                                              const std::map<std::string, std::string>& marker_map);

/// Position of marker m at time t (s from the first frame), linear between
/// frames; NaN past the ends or when either neighbouring frame is a gap (gaps
/// are never bridged).
Eigen::Vector3d SampleMarker(const MocapData& data, int marker, double t);

/// Compares; InputError when the trials do not overlap or too few markers match.
Comparison CompareTrajectories(const MocapData& measured, const MocapData& simulated, const CompareOptions& options);

/// The rigid transform (R, t) minimising sum |R a_i + t - b_i|^2 (Umeyama
/// 1991 without scale; a proper rotation). a, b: #points x 3.
void RigidRegistration(const std::vector<Eigen::Vector3d>& a, const std::vector<Eigen::Vector3d>& b,
                       Eigen::Matrix3d* rotation, Eigen::Vector3d* translation);

/// Spearman's rank correlation of a with b (equal lengths): the Pearson
/// correlation of their ranks, ties given their mean rank. NaN for fewer than
/// three pairs or when either side is constant. Over a set of gaits: does
/// the simulator order them as the robot does?
double RankCorrelation(const std::vector<double>& a, const std::vector<double>& b);

/// metrics.json ("format": "softlab.metrics/1"): every scalar of the
/// comparison, per-marker metrics and the transform; NaN as null.
Json ComparisonJson(const Comparison& comparison, const CompareOptions& options);

}  // namespace softlab
