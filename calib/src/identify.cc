#include "softlab/calib/identify.h"

#include <ceres/ceres.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <functional>
#include <iterator>

#include "fit_statistics.h"
#include "softlab/core/error.h"
#include "softlab/core/io.h"
#include "softlab/core/parallel.h"
#include "softlab/validate/compare.h"
#include "softlab/validate/synthetic_log.h"

namespace softlab {
namespace {

// The lags are settled when none moves by more than this share of a frame
// after a fit.
constexpr double kLagSettled = 0.1;

double& ScaleOf(RobotScales* scales, RobotParameter parameter) {
  switch (parameter) {
    case RobotParameter::kFriction: return scales->friction;
    case RobotParameter::kForce: return scales->force;
    case RobotParameter::kStiffness: return scales->stiffness;
    case RobotParameter::kDamping: return scales->damping;
    case RobotParameter::kDelay: return scales->rise_time;
    case RobotParameter::kHeating: return scales->heating;
    case RobotParameter::kCooling: return scales->cooling;
  }
  return scales->friction;
}

// A lumped robot's actuators have a rise time; a soft robot's wires heat and cool.
bool Applies(RobotParameter parameter, bool soft) {
  if (parameter == RobotParameter::kDelay) return !soft;
  if (parameter == RobotParameter::kHeating || parameter == RobotParameter::kCooling) return soft;
  return true;
}

constexpr RobotParameter kAllParameters[] = {RobotParameter::kFriction, RobotParameter::kForce,
                                             RobotParameter::kStiffness, RobotParameter::kDamping,
                                             RobotParameter::kDelay, RobotParameter::kHeating,
                                             RobotParameter::kCooling};

std::string ParameterList(bool soft) {
  std::string list;
  for (RobotParameter p : kAllParameters) {
    if (Applies(p, soft)) list += (list.empty() ? "" : ", ") + std::string(RobotParameterName(p));
  }
  return list;
}

double LogSeconds(const MocapData& log) { return (log.num_frames() - 1) / log.rate_hz; }

// The trial's options with enough periods to cover its log.
GaitOptions Covering(const IdentifyTrial& trial) {
  GaitOptions options = trial.options;
  const double needed = std::ceil((LogSeconds(trial.measured) - options.settle_s) / trial.gait.period_s) -
                        options.warmup_periods;
  options.periods = std::max(options.periods, static_cast<int>(std::max(needed, 1.0)));
  return options;
}

// The soft trial's options with enough controller steps to cover its log.
SoftGaitOptions Covering(const SoftRobotModel& model, const IdentifyTrial& trial) {
  SoftGaitOptions options = trial.soft.options;
  const double needed = std::ceil((LogSeconds(trial.measured) - options.settle_s) / ControlStep(model, options));
  options.steps = std::max(options.steps, static_cast<int>(std::max(needed, 1.0)));
  return options;
}

std::vector<std::string> MarkerNames(const RobotModel& model) {
  std::vector<std::string> names;
  for (const RobotMarker& marker : model.markers) names.push_back(marker.name);
  return names;
}

std::vector<std::string> MarkerNames(const SoftRobotModel& model) {
  std::vector<std::string> names;
  for (const SoftMarker& marker : model.markers) names.push_back(marker.name);
  return names;
}

// The simulated log, or false when the gait blows up on `model`.
bool Simulate(const RobotModel& model, const IdentifyTrial& trial, MocapData* log) {
  const GaitTrace trace = TraceGait(model, trial.gait, Covering(trial), trial.measured.rate_hz);
  if (trace.result.failed) return false;
  *log = MarkerLog(trial.measured.rate_hz, MarkerNames(model), trace.markers);
  return true;
}

bool Simulate(const SoftRobotModel& model, const IdentifyTrial& trial, MocapData* log) {
  const SoftGaitTrace trace =
      TraceSoftGait(model, trial.soft.snn, trial.soft.genes, Covering(model, trial), trial.measured.rate_hz);
  if (trace.result.failed) return false;
  *log = MarkerLog(trial.measured.rate_hz, MarkerNames(model), trace.samples.markers);
  return true;
}

// A trial simulated on the robot scaled by `scales`; false when it blows up.
using TrialSimulator = std::function<bool(const RobotScales& scales, const IdentifyTrial& trial, MocapData* log)>;

// One trial's alignment, held while Ceres runs: the lag, the simulated
// frames of the common window and the measured markers sampled there.
struct Alignment {
  double lag_s{0.0};
  std::vector<std::pair<int, int>> pairs;  // (measured, simulated) markers
  std::vector<int> frames;                 // simulated frames
  std::vector<Eigen::Vector3d> measured;   // frames x pairs, NaN where gapped
  int residuals() const { return static_cast<int>(3 * frames.size() * pairs.size()); }
};

Alignment Align(const MocapData& simulated, const IdentifyTrial& trial, const IdentifyOptions& options) {
  CompareOptions compare;
  compare.period_s = trial.period_s();
  compare.max_lag_s = options.max_lag_s >= 0 ? options.max_lag_s : std::max(compare.period_s, kDefaultMaxLag);
  const Comparison c = CompareTrajectories(trial.measured, simulated, compare);
  Alignment a;
  a.lag_s = c.time_lag_s;
  a.pairs = MatchMarkers(trial.measured, simulated, {});
  const double measured_s = (trial.measured.num_frames() - 1) / trial.measured.rate_hz;
  for (int f = 0; f < simulated.num_frames(); ++f) {
    const double t = f / simulated.rate_hz + a.lag_s;
    if (t < 0 || t > measured_s) continue;
    a.frames.push_back(f);
    for (const auto& [m, s] : a.pairs) a.measured.push_back(SampleMarker(trial.measured, m, t));
  }
  return a;
}

// Aligned measured minus simulated positions of every marker sample, after
// the best rigid motion of the measured onto the simulated (zero where a
// sample is gapped); returns their sum of squares.
double Residuals(const Alignment& a, const MocapData& simulated, double* out) {
  std::vector<Eigen::Vector3d> from, to;
  for (size_t i = 0; i < a.frames.size(); ++i) {
    for (size_t k = 0; k < a.pairs.size(); ++k) {
      const Eigen::Vector3d& m = a.measured[i * a.pairs.size() + k];
      if (m.allFinite()) {
        from.push_back(m);
        to.push_back(simulated.at(a.frames[i], a.pairs[k].second));
      }
    }
  }
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  if (from.size() >= 3) RigidRegistration(from, to, &rotation, &translation);
  double squares = 0;
  int r = 0;
  for (size_t i = 0; i < a.frames.size(); ++i) {
    for (size_t k = 0; k < a.pairs.size(); ++k) {
      const Eigen::Vector3d& m = a.measured[i * a.pairs.size() + k];
      const Eigen::Vector3d e = m.allFinite() ? Eigen::Vector3d(rotation * m + translation -
                                                             simulated.at(a.frames[i], a.pairs[k].second))
                                          : Eigen::Vector3d::Zero();
      for (int j = 0; j < 3; ++j) out[r++] = e[j];
      squares += e.squaredNorm();
    }
  }
  return squares;
}

// The residuals of every trial, trial t's simulated log at logs[first + t].
void FillTrialResiduals(const std::vector<Alignment>& alignments, const std::vector<MocapData>& logs, size_t first,
                        double* out) {
  for (size_t t = 0; t < alignments.size(); ++t) {
    Residuals(alignments[t], logs[first + t], out);
    out += alignments[t].residuals();
  }
}

// Residuals of every trial and their Jacobian in u = log(scale), by forward
// differences (backward at the upper bound); the centre and the perturbed
// points of all trials run as one parallel batch. Ceres sees u, bounded to
// log([kMinScale, kMaxScale]).
class TrialResiduals : public ceres::CostFunction {
 public:
  TrialResiduals(const TrialSimulator* simulate, const std::vector<IdentifyTrial>* trials,
                 const std::vector<Alignment>* alignments, const IdentifyOptions* options, double relative_step,
                 std::atomic<int>* simulations)
      : simulate_(simulate), trials_(trials), alignments_(alignments), options_(options),
        relative_step_(relative_step), simulations_(simulations) {
    int count = 0;
    for (const Alignment& a : *alignments) count += a.residuals();
    set_num_residuals(count);
    mutable_parameter_block_sizes()->push_back(static_cast<int>(options->parameters.size()));
  }

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const int k = static_cast<int>(options_->parameters.size());
    const std::vector<double> u(parameters[0], parameters[0] + k);
    std::vector<std::vector<double>> points = {u};
    std::vector<double> step(k, 0.0);
    const bool jacobian = jacobians != nullptr && jacobians[0] != nullptr;
    if (jacobian) {
      for (int i = 0; i < k; ++i) {
        std::vector<double> moved = u;
        const bool up = u[i] + relative_step_ <= std::log(kMaxScale);
        moved[i] = up ? u[i] + relative_step_ : u[i] - relative_step_;
        step[i] = moved[i] - u[i];
        points.push_back(moved);
      }
    }
    const int trials = static_cast<int>(trials_->size());
    std::vector<MocapData> logs(points.size() * trials);
    std::vector<char> ok(logs.size(), 0);
    ParallelFor(static_cast<int>(logs.size()), options_->threads, [&](int run) {
      const std::vector<double>& point = points[run / trials];
      std::vector<double> scales(k);
      for (int i = 0; i < k; ++i) scales[i] = std::exp(point[i]);
      ok[run] = (*simulate_)(WithScales(options_->parameters, scales), (*trials_)[run % trials], &logs[run]);
    });
    *simulations_ += static_cast<int>(logs.size());
    for (char good : ok) {
      if (!good) return false;  // a blown-up run is an unusable step, never a residual
    }
    auto fill = [&](size_t point, double* out) { FillTrialResiduals(*alignments_, logs, point * trials, out); };
    fill(0, residuals);
    if (jacobian) {
      std::vector<double> moved(num_residuals());
      for (int i = 0; i < k; ++i) {
        fill(1 + i, moved.data());
        for (int r = 0; r < num_residuals(); ++r) jacobians[0][r * k + i] = (moved[r] - residuals[r]) / step[i];
      }
    }
    return true;
  }

 private:
  const TrialSimulator* simulate_;
  const std::vector<IdentifyTrial>* trials_;
  const std::vector<Alignment>* alignments_;
  const IdentifyOptions* options_;
  double relative_step_;
  std::atomic<int>* simulations_;
};

// The RMS marker error of each trial under its alignment, on the simulated
// log the alignment was made on.
std::vector<double> TrialRmse(const std::vector<Alignment>& alignments, const std::vector<MocapData>& logs) {
  std::vector<double> rmse;
  for (size_t t = 0; t < alignments.size(); ++t) {
    std::vector<double> out(alignments[t].residuals());
    const double squares = Residuals(alignments[t], logs[t], out.data());
    int seen = 0;
    for (const Eigen::Vector3d& m : alignments[t].measured) seen += m.allFinite() ? 1 : 0;
    rmse.push_back(seen > 0 ? std::sqrt(squares / seen) : NAN);
  }
  return rmse;
}

// The simulated log of a trial on the robot scaled by `scales`;
// SimulationError when it blows up.
MocapData SimulatedLog(const TrialSimulator& simulate, const std::string& robot, const RobotScales& scales,
                       const IdentifyTrial& trial) {
  MocapData log;
  if (!simulate(scales, trial, &log)) throw SimulationError(trial.label + ": the gait blows up on robot '" + robot + "'");
  return log;
}

// A trial at its simulation step times `factor` (the controller's kept),
// the step set explicitly.
using TrialRefiner = std::function<IdentifyTrial(const IdentifyTrial& trial, double factor)>;

// The simulation step of a trial its refiner returned.
double StepOf(const IdentifyTrial& trial) {
  return trial.soft.genes.empty() ? trial.options.dt_s : trial.soft.options.sim.dt_s;
}

// The simulators and sizes of the mesh levels of the estimate: none, or two.
struct FinerMeshes {
  std::vector<TrialSimulator> simulators;
  std::vector<double> h;  // the model's size, then the two finer ones (relative)
};

// Step refinements of the estimate, and their formal orders (backward Euler
// in the step, linear tets in the mesh size).
constexpr double kStepFactors[] = {0.5, 0.25};
constexpr double kIdentifyStepOrder = 1.0;
constexpr double kIdentifyMeshOrder = 2.0;

IdentifyResult FitScales(const TrialSimulator& simulate, const TrialRefiner& refine, const FinerMeshes& finer,
                         const std::string& robot, const std::vector<IdentifyTrial>& trials,
                         const IdentifyOptions& options, double relative_step, const std::vector<double>& from = {});

// The scales refitted at finer discretisations from the fit's u = log(scale),
// with the Jacobian in u at the fit, under the final alignments (held).
DiscretisationError EstimateScalesDiscretisation(const TrialSimulator& simulate, const TrialRefiner& refine,
                                                 const FinerMeshes& finer, const std::string& robot,
                                                 const std::vector<IdentifyTrial>& trials,
                                                 const std::vector<Alignment>& alignments,
                                                 const IdentifyOptions& options, double relative_step,
                                                 const Eigen::MatrixXd& jacobian, const std::vector<double>& u,
                                                 const FitSummary& fit, std::atomic<int>* simulations) {
  const auto start = std::chrono::steady_clock::now();
  const int before = *simulations;
  const int k = static_cast<int>(u.size());
  // The levels: the finer meshes (if any), then the smaller steps.
  std::vector<const TrialSimulator*> level_simulators;
  std::vector<std::vector<IdentifyTrial>> level_trials;
  std::vector<RefinedFit> labels;
  for (size_t m = 0; m < finer.simulators.size(); ++m) {
    level_simulators.push_back(&finer.simulators[m]);
    level_trials.push_back(trials);
    labels.emplace_back();
    labels.back().refined = "mesh";
    labels.back().size = finer.h[m + 1];
  }
  for (double factor : kStepFactors) {
    level_simulators.push_back(&simulate);
    std::vector<IdentifyTrial> refined;
    for (const IdentifyTrial& trial : trials) refined.push_back(refine(trial, factor));
    level_trials.push_back(refined);
    labels.emplace_back();
    labels.back().refined = "step";
  }
  const int levels = static_cast<int>(level_trials.size());
  int n = 0;
  for (const Alignment& a : alignments) n += a.residuals();
  const int count = static_cast<int>(trials.size());
  // Every level's trials in one parallel batch.
  const LevelResiduals evaluate = [&](const std::vector<int>& active, const std::vector<std::vector<double>>& points,
                                      std::vector<std::vector<double>>* residuals) {
    std::vector<MocapData> logs(active.size() * count);
    std::vector<char> ok(logs.size(), 0);
    ParallelFor(static_cast<int>(logs.size()), options.threads, [&](int run) {
      const std::vector<double>& u_level = points[run / count];
      std::vector<double> scales(k);
      for (int i = 0; i < k; ++i) scales[i] = std::exp(u_level[i]);
      const int level = active[run / count];
      ok[run] = (*level_simulators[level])(WithScales(options.parameters, scales), level_trials[level][run % count],
                                           &logs[run]);
    });
    *simulations += static_cast<int>(logs.size());
    for (size_t j = 0; j < active.size(); ++j) {
      if (std::find(ok.begin() + j * count, ok.begin() + (j + 1) * count, 0) != ok.begin() + (j + 1) * count) continue;
      (*residuals)[j].resize(n);
      FillTrialResiduals(alignments, logs, j * count, (*residuals)[j].data());
    }
  };
  std::vector<double> sigma_u(k), lower(k, std::log(kMinScale)), upper(k, std::log(kMaxScale));
  for (int i = 0; i < k; ++i) sigma_u[i] = fit.sigmas[i] / fit.values[i];  // sigma(log s) = sigma(s) / s
  std::vector<RefinedFit> refits = ChordRefits(jacobian, u, sigma_u, lower, upper, levels, evaluate);
  for (int l = 0; l < levels; ++l) {
    RefinedFit& level = refits[l];
    level.refined = labels[l].refined;
    level.size = labels[l].size;
    if (!level.converged) {
      // The chord steps do not settle, or step where the robot blows up (the
      // finer level is far from the fit): the whole fit there, from the
      // fitted scales, one start, its own alignments.
      IdentifyOptions plain = options;
      plain.several_starts = false;
      plain.discretisation = false;
      try {
        const IdentifyResult again = FitScales(*level_simulators[l], refine, {}, robot, level_trials[l], plain,
                                               relative_step, u);
        *simulations += again.simulations;
        level.iterations += again.iterations;
        level.converged = again.fit.converged;
        for (int i = 0; i < k; ++i) level.values[i] = std::log(again.fit.values[i]);
        if (!level.converged) level.failure = NotConverged(again.iterations);
      } catch (const SimulationError&) {
        level.converged = false;
        level.failure = "blows up";
      }
      level.failed = !level.converged;  // a fit that ran out or blew up: unknown
    }
    for (double& v : level.values) v = level.failed ? NAN : std::exp(v);
  }
  const double dt = StepOf(refine(trials.front(), 1.0));
  for (int l = 0; l < levels; ++l) refits[l].dt_s = StepOf(level_trials[l].front());
  for (size_t m = 0; m < finer.simulators.size(); ++m) refits[m].dt_s = dt;
  DiscretisationError out = CombineRefinements(fit.values, fit.sigmas, refits, finer.h, {1.0, 0.5, 0.25},
                                               kIdentifyMeshOrder, kIdentifyStepOrder);
  out.dt_s = dt;
  out.simulations = *simulations - before;
  out.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

// The fit of calib/identify.h on any robot `simulate` runs; `robot` names it.
// From `from` (u = log(scale)) when given, else from the model as given
// (and, with several_starts, from 0.6 and 1.6 of it).
IdentifyResult FitScales(const TrialSimulator& simulate, const TrialRefiner& refine, const FinerMeshes& finer,
                         const std::string& robot, const std::vector<IdentifyTrial>& trials,
                         const IdentifyOptions& options, double relative_step, const std::vector<double>& from) {
  const auto start = std::chrono::steady_clock::now();
  if (trials.empty()) throw InputError("identify: no trials");
  const int k = static_cast<int>(options.parameters.size());
  if (k == 0) throw InputError("identify: no parameters to fit");
  IdentifyResult result;
  std::atomic<int> simulations{0};
  // Aligned on the model as given.
  std::vector<Alignment> alignments;
  std::vector<MocapData> logs;  // the simulated logs the alignments were made on
  for (const IdentifyTrial& trial : trials) {
    if (trial.measured.num_frames() < 2) throw InputError(trial.log_file + ": the log has fewer than two frames");
    try {
      logs.push_back(SimulatedLog(simulate, robot, RobotScales(), trial));
      alignments.push_back(Align(logs.back(), trial, options));
    } catch (const InputError& e) {
      throw InputError(trial.log_file + ": " + e.what());  // which log's markers do not match
    }
    if (alignments.back().pairs.size() < 3) {
      throw InputError(trial.log_file + ": only " + std::to_string(alignments.back().pairs.size()) +
                       " of its markers match the robot's; identification needs 3");
    }
  }
  result.rmse_before_m = TrialRmse(alignments, logs);
  result.simulated_before = logs;

  std::vector<double> best(k, 0.0);  // u = log(scale)
  double best_cost = INFINITY;
  std::vector<std::vector<double>> starts = {from.empty() ? std::vector<double>(k, 0.0) : from};
  if (options.several_starts && from.empty()) {
    starts.push_back(std::vector<double>(k, std::log(0.6)));
    starts.push_back(std::vector<double>(k, std::log(1.6)));
  }
  ceres::Solver::Summary summary;
  int points = 0;
  for (int alignment = 0; alignment < std::max(options.alignments, 1); ++alignment) {
    // From several starts (the first round only): stick and slip make the
    // cost's landscape rough, and a fit from one start can end in a valley
    // that fits clearly worse than the truth's.
    result.starts += static_cast<int>(starts.size());
    for (const std::vector<double>& origin : starts) {
      std::vector<double> u = origin;
      auto* cost = new TrialResiduals(&simulate, &trials, &alignments, &options, relative_step, &simulations);
      points = cost->num_residuals();
      ceres::Problem problem;
      problem.AddResidualBlock(cost, nullptr, u.data());
      for (int i = 0; i < k; ++i) {
        problem.SetParameterLowerBound(u.data(), i, std::log(kMinScale));
        problem.SetParameterUpperBound(u.data(), i, std::log(kMaxScale));
      }
      ceres::Solver::Summary run;
      SolveQuietly(&problem, options.max_iterations, &run);
      result.iterations += static_cast<int>(run.iterations.size());
      // (A start whose very first run blows up leaves no usable fit.)
      if (run.IsSolutionUsable() && run.final_cost < best_cost) {
        best_cost = run.final_cost;
        best = u;
        summary = run;
      }
    }
    if (!std::isfinite(best_cost)) throw SimulationError("identify: the robot blows up from every start");
    // Re-align on the fitted model; done when no lag moves.
    std::vector<double> scales(k);
    for (int i = 0; i < k; ++i) scales[i] = std::exp(best[i]);
    double moved = 0;
    for (size_t t = 0; t < trials.size(); ++t) {
      logs[t] = SimulatedLog(simulate, robot, WithScales(options.parameters, scales), trials[t]);
      Alignment next = Align(logs[t], trials[t], options);
      moved = std::max(moved, std::abs(next.lag_s - alignments[t].lag_s));
      alignments[t] = next;
    }
    starts = {best};
    best_cost = INFINITY;  // the cost under the new alignment is measured afresh
    if (moved < kLagSettled * (1 / trials[0].measured.rate_hz)) break;
  }
  std::vector<double> scales(k);
  for (int i = 0; i < k; ++i) scales[i] = std::exp(best[i]);
  result.scales = WithScales(options.parameters, scales);
  result.rmse_after_m = TrialRmse(alignments, logs);  // the last alignment's logs are the fitted robot's
  result.simulated_after = logs;
  for (const Alignment& a : alignments) result.lag_s.push_back(a.lag_s);

  FitSummary& fit = result.fit;
  for (RobotParameter p : options.parameters) fit.names.push_back(std::string(RobotParameterName(p)) + "_scale");
  fit.values = scales;
  fit.points = points;
  fit.converged = summary.termination_type == ceres::CONVERGENCE;
  fit.termination = std::string(ceres::TerminationTypeToString(summary.termination_type)) + ": " + summary.message;

  // The covariance from the Jacobian at the fit, times the residual variance.
  // A parameter whose column is zero (the trials do not see it) is left out,
  // its sigma unknown; the others' covariance is that of the rest.
  // (Under the final alignment, whose window may differ from the fit's.)
  TrialResiduals at(&simulate, &trials, &alignments, &options, relative_step, &simulations);
  points = at.num_residuals();
  Eigen::MatrixXd jacobian(points, k);
  double final_squares = 0;
  {
    std::vector<double> r(points), j(static_cast<size_t>(points) * k);
    const double* block = best.data();
    double* jacobians[1] = {j.data()};
    if (!at.Evaluate(&block, r.data(), jacobians)) throw SimulationError("identify: the fitted robot blows up");
    for (int row = 0; row < points; ++row) {
      final_squares += r[row] * r[row];
      for (int c = 0; c < k; ++c) jacobian(row, c) = j[static_cast<size_t>(row) * k + c];
    }
  }
  const Eigen::VectorXd norms = jacobian.colwise().norm();
  std::vector<int> seen;
  for (int i = 0; i < k; ++i) {
    if (norms[i] > 1e-9 * norms.maxCoeff()) seen.push_back(i);
  }
  std::vector<double> covariance(k * k, NAN);
  const double variance = final_squares / std::max(points - static_cast<int>(seen.size()), 1);
  Eigen::MatrixXd normal(seen.size(), seen.size());
  for (size_t a = 0; a < seen.size(); ++a)
    for (size_t b = 0; b < seen.size(); ++b) normal(a, b) = jacobian.col(seen[a]).dot(jacobian.col(seen[b]));
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(normal);
  if (!seen.empty() && ldlt.info() == Eigen::Success && ldlt.isPositive() && ldlt.vectorD().minCoeff() > 0) {
    const Eigen::MatrixXd inverse = ldlt.solve(Eigen::MatrixXd::Identity(seen.size(), seen.size()));
    // sigma(scale) = scale sigma(log scale): cov_ij = s_i s_j cov(u_i, u_j).
    for (size_t a = 0; a < seen.size(); ++a)
      for (size_t b = 0; b < seen.size(); ++b)
        covariance[k * seen[a] + seen[b]] = variance * inverse(a, b) * scales[seen[a]] * scales[seen[b]];
  }
  SetUncertainties(covariance, k, &fit);
  fit.rmse = std::sqrt(final_squares / std::max(points, 1));
  fit.points = points;
  if (options.discretisation && !fit.converged) {
    result.discretisation.not_estimated = kNotConvergedFit;
  } else if (options.discretisation) {
    result.discretisation = EstimateScalesDiscretisation(simulate, refine, finer, robot, trials, alignments, options,
                                                         relative_step, jacobian, best, fit, &simulations);
  }
  for (int i = 0; i < k; ++i) {
    const std::string name = RobotParameterName(options.parameters[i]);
    if (std::find(seen.begin(), seen.end(), i) == seen.end()) {
      result.not_identifiable.push_back(name + ": the trials do not change with it (its scale stays at " +
                                        FormatNumber(scales[i]) + ")");
    } else if (!(fit.sigmas[i] <= scales[i])) {
      result.not_identifiable.push_back(name + ": its sigma " + FormatNumber(fit.sigmas[i]) + " is larger than its " +
                                        "scale " + FormatNumber(scales[i]) + ": the trials do not determine it");
    }
    for (int j = i + 1; j < k; ++j) {
      if (std::abs(fit.correlation[i][j]) > 0.95) {
        result.not_identifiable.push_back(name + " and " + RobotParameterName(options.parameters[j]) +
                                          ": correlation " + FormatNumber(fit.correlation[i][j]) +
                                          ": the trials cannot tell them apart");
      }
    }
  }
  result.simulations = simulations;
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace

const char* RobotParameterName(RobotParameter parameter) {
  switch (parameter) {
    case RobotParameter::kFriction: return "friction";
    case RobotParameter::kForce: return "force";
    case RobotParameter::kStiffness: return "stiffness";
    case RobotParameter::kDamping: return "damping";
    case RobotParameter::kDelay: return "delay";
    case RobotParameter::kHeating: return "heating";
    case RobotParameter::kCooling: return "cooling";
  }
  return "";
}

std::vector<RobotParameter> ParseRobotParameters(const std::string& list, bool soft) {
  std::vector<RobotParameter> parameters;
  size_t start = 0;
  while (start <= list.size()) {
    const size_t comma = list.find(',', start);
    const std::string name = list.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    bool found = false;
    for (RobotParameter p : kAllParameters) {
      if (name == RobotParameterName(p)) {
        if (!Applies(p, soft)) {
          throw InputError("--params: a " + std::string(soft ? "soft" : "lumped") + " robot has no '" + name +
                           "' (" + ParameterList(soft) + ")");
        }
        if (std::find(parameters.begin(), parameters.end(), p) != parameters.end()) {
          throw InputError("--params: '" + name + "' is named twice");
        }
        parameters.push_back(p);
        found = true;
      }
    }
    if (!found) {
      throw InputError("--params: unknown parameter '" + name + "' (" + ParameterList(soft) + ")");
    }
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return parameters;
}

std::vector<double> ScalesOf(const RobotScales& scales, const std::vector<RobotParameter>& parameters) {
  RobotScales copy = scales;
  std::vector<double> values;
  for (RobotParameter p : parameters) values.push_back(ScaleOf(&copy, p));
  return values;
}

RobotScales WithScales(const std::vector<RobotParameter>& parameters, const std::vector<double>& values) {
  RobotScales scales;
  for (size_t i = 0; i < parameters.size(); ++i) ScaleOf(&scales, parameters[i]) = values[i];
  return scales;
}

namespace {

TrialSimulator LumpedSimulator(const RobotModel& model) {
  return [&model](const RobotScales& scales, const IdentifyTrial& trial, MocapData* log) {
    return Simulate(ScaledRobot(model, scales), trial, log);
  };
}

TrialSimulator SoftSimulator(const SoftRobotModel& model) {
  return [&model](const RobotScales& scales, const IdentifyTrial& trial, MocapData* log) {
    return Simulate(ScaledSoftRobot(model, scales), trial, log);
  };
}

IdentifyTrial LumpedRefined(IdentifyTrial trial, double factor) {
  trial.options.dt_s *= factor;
  return trial;
}

TrialRefiner SoftRefiner(const SoftRobotModel& model) {
  return [&model](IdentifyTrial trial, double factor) {
    SoftGaitOptions& options = trial.soft.options;
    options.control_dt_s = ControlStep(model, options);  // the controller's timing kept
    options.sim.dt_s = SoftStep(model, options.sim) * factor;
    return trial;
  };
}

void CheckParameters(const std::vector<RobotParameter>& parameters, bool soft, const std::string& robot) {
  for (RobotParameter p : parameters) {
    if (!Applies(p, soft)) {
      throw InputError("identify: robot '" + robot + "' has no '" + RobotParameterName(p) + "' (" +
                       ParameterList(soft) + ")");
    }
  }
}

// `trial` (its gait set) recorded on the robot `simulate` runs, scaled by
// `truth`, at `rate_hz` as `degradation` says.
IdentifyTrial Recorded(IdentifyTrial trial, const TrialSimulator& simulate, const RobotScales& truth, double rate_hz,
                       const LogDegradation& degradation) {
  trial.log_file = trial.label;
  trial.measured.rate_hz = rate_hz;  // no frames: the gait's own length
  MocapData clean;
  if (!simulate(truth, trial, &clean)) throw SimulationError(trial.label + ": the stand-in robot blows up");
  trial.measured = DegradeLog(clean, degradation);
  return trial;
}

}  // namespace

MocapData SimulatedLog(const RobotModel& model, const IdentifyTrial& trial) {
  return SimulatedLog(LumpedSimulator(model), model.name, RobotScales(), trial);
}

MocapData SimulatedLog(const SoftRobotModel& model, const IdentifyTrial& trial) {
  return SimulatedLog(SoftSimulator(model), model.name, RobotScales(), trial);
}

IdentifyResult IdentifyRobot(const RobotModel& model, const std::vector<IdentifyTrial>& trials,
                             const IdentifyOptions& options) {
  CheckParameters(options.parameters, false, model.name);
  for (const IdentifyTrial& trial : trials) {
    if (!trial.soft.genes.empty()) throw InputError(trial.label + ": a soft robot's gait, for lumped robot '" +
                                                    model.name + "'");
  }
  return FitScales(LumpedSimulator(model), LumpedRefined, {}, model.name, trials, options,
                   options.relative_step > 0 ? options.relative_step : kLumpedStep);
}

double MeshSize(const TetMesh& mesh) {
  double volume = 0;
  for (int t = 0; t < mesh.T.rows(); ++t) volume += std::abs(TetVolume(mesh, t));
  return std::cbrt(volume / std::max<Eigen::Index>(mesh.T.rows(), 1));
}

IdentifyResult IdentifyRobot(const SoftRobotModel& model, const std::vector<IdentifyTrial>& trials,
                             const IdentifyOptions& options, const std::vector<SoftRobotModel>& finer_meshes) {
  CheckParameters(options.parameters, true, model.name);
  FinerMeshes finer;
  if (!finer_meshes.empty()) {
    if (finer_meshes.size() != 2) throw InputError("identify: the mesh estimate takes the robot on two finer meshes");
    finer.h = {1.0};
    const double size = MeshSize(model.mesh);
    for (const SoftRobotModel& other : finer_meshes) {
      const std::string what = "identify: " + other.source_path + ": ";
      if (other.muscles.size() != model.muscles.size() || other.groups.size() != model.groups.size()) {
        throw InputError(what + "its muscles differ from robot '" + model.name + "''s: not the same robot");
      }
      if (other.markers.size() != model.markers.size()) {
        throw InputError(what + "its markers differ from robot '" + model.name + "''s: not the same robot");
      }
      for (size_t m = 0; m < model.markers.size(); ++m) {
        if (other.markers[m].name != model.markers[m].name) {
          throw InputError(what + "marker '" + other.markers[m].name + "' is '" + model.markers[m].name +
                           "' in robot '" + model.name + "': not the same robot");
        }
      }
      finer.h.push_back(MeshSize(other.mesh) / size);
      if (!(finer.h.back() < finer.h[finer.h.size() - 2])) {
        throw InputError(what + "its mesh (size " + FormatNumber(MeshSize(other.mesh) * 1e3) + " mm) is not finer "
                         "than the one before it (" + FormatNumber(finer.h[finer.h.size() - 2] * size * 1e3) + " mm)");
      }
      finer.simulators.push_back(SoftSimulator(other));
    }
  }
  for (const IdentifyTrial& trial : trials) {
    if (trial.soft.genes.empty()) throw InputError(trial.label + ": no controller genes for soft robot '" +
                                                   model.name + "'");
  }
  return FitScales(SoftSimulator(model), SoftRefiner(model), finer, model.name, trials, options,
                   options.relative_step > 0 ? options.relative_step : kSoftStep);
}

IdentifyTrial StandInTrial(const RobotModel& model, const RobotScales& truth, const Gait& gait,
                           const GaitOptions& options, double rate_hz, const LogDegradation& degradation,
                           const std::string& label) {
  IdentifyTrial trial;
  trial.label = label;
  trial.gait = gait;
  trial.options = options;
  return Recorded(trial, LumpedSimulator(model), truth, rate_hz, degradation);
}

IdentifyTrial StandInTrial(const SoftRobotModel& model, const RobotScales& truth, const SoftTrialGait& gait,
                           double rate_hz, const LogDegradation& degradation, const std::string& label) {
  IdentifyTrial trial;
  trial.label = label;
  trial.soft = gait;
  return Recorded(trial, SoftSimulator(model), truth, rate_hz, degradation);
}

}  // namespace softlab
