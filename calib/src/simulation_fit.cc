#include "softlab/calib/simulation_fit.h"

#include <ceres/ceres.h>
#include <glog/logging.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <iterator>

#include "fit_statistics.h"
#include "softlab/core/error.h"
#include "softlab/sim/elasticity.h"
#include "softlab/sim/stretch_batch.h"

namespace softlab {
namespace {

enum class Which { kFem, kPbd };

// A CG tolerance no step reaches (see WithParameters).
constexpr double kFixedIterationsTolerance = 1e-14;
// softlab-fem's tolerance on each step's correction in a fit: its curve then
// moves by about 1e-6 of a step's displacement with the parameters, far
// below what the fit's central differences (1% of each parameter) resolve.
constexpr double kSoftlabFemFitTolerance = 1e-6;

// Damping starts tried, as multiples of the analytic guess.
const double kDampingStartFactors[] = {0.5, 1.0, 2.0, 4.0, 8.0};

// Applies the two fitted parameters to a setup.
StretchOptions WithParameters(StretchOptions setup, Which which, const double* p, double duration_s) {
  if (which == Which::kFem) {
    // The curve's own finite-element body: Bullet's (fem) unless softlab-fem.
    if (setup.model != StretchModel::kSoftlabFem) setup.model = StretchModel::kFem;
    setup.youngs_modulus_pa = p[0];
    setup.damping_s = p[1];
    // fem: every step runs the same number of CG iterations, since a
    // tolerance test that stops early at some parameters and not at others
    // would make the curve jump, and central differences meaningless.
    setup.solver_tolerance =
        setup.model == StretchModel::kFem ? kFixedIterationsTolerance : kSoftlabFemFitTolerance;
  } else {
    setup.model = StretchModel::kPbd;
    setup.pbd_stiffness = p[0];
    setup.pbd_damping = p[1];
  }
  setup.duration_s = duration_s;
  setup.stop_when_settled = false;
  return setup;
}

// A refinement of the curves' discretisation: the mesh resolution times
// `mesh` (and at least `more` cells across, so that resolution 1 still
// gives three sizes: 1, 2, 3), the step times `step`.
struct Refinement {
  double mesh{1.0};
  double step{1.0};
  int more{0};
};
constexpr Refinement kRefinements[] = {{1.5, 1.0, 1}, {2.0, 1.0, 2}, {1.0, 0.5, 0}, {1.0, 0.25, 0}};
// Formal orders: linear tets' displacement in the mesh size; backward Euler in the step.
constexpr double kFemMeshOrder = 2.0;
constexpr double kStepOrder = 1.0;
// Position-based dynamics has none: its parameters hold only at their settings.
constexpr double kNoTheory = 0.0;

int RefinedResolution(int resolution, Refinement refinement) {
  return std::max(static_cast<int>(std::lround(resolution * refinement.mesh)), resolution + refinement.more);
}

// A curve's setup at a refinement.
StretchOptions Refined(StretchOptions setup, Refinement refinement) {
  if (refinement.mesh != 1.0) {
    const int resolution = RefinedResolution(setup.resolution, refinement);
    // Bullet's fem runs a fixed number of CG iterations: as many more as
    // the mesh is finer, so that the refit measures the mesh, not the solver.
    setup.solver_max_iterations =
        static_cast<int>(std::ceil(setup.solver_max_iterations * double(resolution) / setup.resolution));
    setup.resolution = resolution;
  }
  setup.dt_s *= refinement.step;
  return setup;
}

// The stretch runs of every curve at parameters `p`, at a refinement.
void AddRuns(const std::vector<CreepCurve>& curves, Which which, const double* p, Refinement refinement,
             std::vector<StretchOptions>* runs) {
  for (const CreepCurve& c : curves) {
    runs->push_back(Refined(WithParameters(c.setup, which, p, std::max(c.time_s.back(), c.setup.dt_s)), refinement));
  }
}

// Residuals (simulated minus measured length, m) of every curve, from the
// outcomes of one parameter set's runs, which start at outcomes[first].
void FillResiduals(const std::vector<CreepCurve>& curves, const std::vector<StretchOutcome>& outcomes, size_t first,
                   double* out) {
  int r = 0;
  for (size_t i = 0; i < curves.size(); ++i) {
    const CreepCurve& c = curves[i];
    const StretchCurve& simulated = outcomes[first + i].result.curve;
    for (size_t s = 0; s < c.time_s.size(); ++s) out[r++] = InterpolateLength(simulated, c.time_s[s]) - c.length_m[s];
  }
}

// True if the `count` outcomes from outcomes[first] (all by default) ran.
bool AllOk(const std::vector<StretchOutcome>& outcomes, size_t first = 0, size_t count = SIZE_MAX) {
  for (size_t i = first; i < outcomes.size() && i - first < count; ++i) {
    if (!outcomes[i].ok) return false;
  }
  return true;
}

// Residuals (simulated minus measured length, m) of every curve, and their
// Jacobian by central differences: the centre and the 2 x 2 perturbed
// parameter sets are simulated in one parallel batch. A perturbation that
// would leave the bounds is clamped to them (the difference then spans less).
// Ceres sees scaled parameters q = p / scale (about 1 each), so its step and
// parameter tolerances treat a modulus in Pa and a damping in s alike.
class CurveResiduals : public ceres::CostFunction {
 public:
  CurveResiduals(const std::vector<CreepCurve>* curves, Which which, const SimulationFitOptions& options,
                 std::vector<double> lower, std::vector<double> upper, std::vector<double> scale,
                 std::atomic<int>* simulations, int num_residuals)
      : curves_(curves), which_(which), options_(options), lower_(std::move(lower)), upper_(std::move(upper)),
        scale_(std::move(scale)), simulations_(simulations) {
    set_num_residuals(num_residuals);
    mutable_parameter_block_sizes()->push_back(2);
  }

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const double p[2] = {parameters[0][0] * scale_[0], parameters[0][1] * scale_[1]};
    std::vector<std::array<double, 2>> points = {{p[0], p[1]}};
    double step[2] = {0, 0};
    if (jacobians != nullptr && jacobians[0] != nullptr) {
      for (int i = 0; i < 2; ++i) {
        const double h = options_.relative_step * std::max(std::abs(p[i]), 1e-9);
        std::array<double, 2> plus = {p[0], p[1]}, minus = {p[0], p[1]};
        plus[i] = std::min(p[i] + h, upper_[i]);
        minus[i] = std::max(p[i] - h, lower_[i]);
        step[i] = plus[i] - minus[i];
        points.push_back(plus);
        points.push_back(minus);
      }
    }
    std::vector<StretchOptions> runs;
    for (const auto& point : points) AddRuns(*curves_, which_, point.data(), {}, &runs);
    std::vector<StretchOutcome> outcomes;
    try {
      outcomes = RunStretchBatch(runs, options_.threads);
    } catch (const InputError&) {
      return false;  // parameters the model refuses: Ceres takes a shorter step
    }
    *simulations_ += static_cast<int>(runs.size());
    if (!AllOk(outcomes)) return false;  // a blown-up run is an unusable step, never a residual
    auto fill = [&](size_t k, double* out) { FillResiduals(*curves_, outcomes, k * curves_->size(), out); };
    fill(0, residuals);
    if (points.size() > 1) {
      std::vector<double> plus(num_residuals()), minus(num_residuals());
      for (int i = 0; i < 2; ++i) {
        fill(1 + 2 * i, plus.data());
        fill(2 + 2 * i, minus.data());
        for (int r = 0; r < num_residuals(); ++r) {
          // d r / d q_i = d r / d p_i * scale_i
          jacobians[0][r * 2 + i] = step[i] > 0 ? (plus[r] - minus[r]) / step[i] * scale_[i] : 0.0;
        }
      }
    }
    return true;
  }

 private:
  const std::vector<CreepCurve>* curves_;
  Which which_;
  SimulationFitOptions options_;
  std::vector<double> lower_, upper_, scale_;
  std::atomic<int>* simulations_;
};

SimulationFitSummary Fit(const std::vector<CreepCurve>& curves, const SimulationFitOptions& options, Which which,
                         std::vector<double> p, const std::vector<double>& lower, const std::vector<double>& upper);

// The estimate's finest sheet (kRefinements[1]) must be one StretchOptions
// takes: refused before the fit simulates anything, not found out after it.
void CheckRefinedResolutions(const std::vector<CreepCurve>& curves, const SimulationFitOptions& options) {
  if (!options.discretisation) return;
  for (const CreepCurve& c : curves) {
    const int finest = RefinedResolution(c.setup.resolution, kRefinements[1]);
    if (finest <= kMaxSheetResolution) continue;
    int largest = 1;
    while (RefinedResolution(largest + 1, kRefinements[1]) <= kMaxSheetResolution) ++largest;
    throw InputError("fit: " + c.label + ": the discretisation estimate refits resolution " +
                     std::to_string(c.setup.resolution) + " at " + std::to_string(finest) + ", above " +
                     std::to_string(kMaxSheetResolution) + " (at most " + std::to_string(largest) +
                     " with the estimate)");
  }
}

// The fit repeated at the refinements (calib/discretisation.h), from the
// converged q with the Jacobian there.
DiscretisationError EstimateDiscretisation(const std::vector<CreepCurve>& curves, Which which,
                                           const SimulationFitOptions& options, const CurveResiduals& cost,
                                           const std::vector<double>& q, const std::vector<double>& scale,
                                           const FitSummary& fit, const std::vector<double>& lower,
                                           const std::vector<double>& upper, std::atomic<int>* simulations) {
  const auto start = std::chrono::steady_clock::now();
  const int before = *simulations;
  const int n = cost.num_residuals();
  std::vector<double> r(n), jq(static_cast<size_t>(n) * 2);
  const double* block = q.data();
  double* jacobians[1] = {jq.data()};
  if (!cost.Evaluate(&block, r.data(), jacobians)) throw SimulationError("fit: the fitted parameters blow up");
  Eigen::MatrixXd jacobian(n, 2);  // d r / d p = (d r / d q) / scale
  for (int row = 0; row < n; ++row)
    for (int i = 0; i < 2; ++i) jacobian(row, i) = jq[2 * row + i] / scale[i];
  const LevelResiduals evaluate = [&](const std::vector<int>& levels, const std::vector<std::vector<double>>& points,
                                      std::vector<std::vector<double>>* residuals) {
    std::vector<StretchOptions> runs;
    for (size_t j = 0; j < levels.size(); ++j) AddRuns(curves, which, points[j].data(), kRefinements[levels[j]], &runs);
    std::vector<StretchOutcome> outcomes;
    try {
      outcomes = RunStretchBatch(runs, options.threads);
    } catch (const InputError&) {
      return;  // parameters the model refuses: every level unknown
    }
    *simulations += static_cast<int>(runs.size());
    for (size_t j = 0; j < levels.size(); ++j) {
      const size_t first = j * curves.size();
      if (!AllOk(outcomes, first, curves.size())) continue;
      (*residuals)[j].resize(n);
      FillResiduals(curves, outcomes, first, (*residuals)[j].data());
    }
  };
  constexpr int kLevels = static_cast<int>(std::size(kRefinements));
  // The pbd bridge's parameters move far off their settings, where the
  // chord steps do not settle: its sensitivity is one linearised step, not a
  // refit (a refit costs several times the bridge's own fit).
  const bool sensitivity = which == Which::kPbd;
  std::vector<RefinedFit> levels =
      ChordRefits(jacobian, fit.values, fit.sigmas, lower, upper, kLevels, evaluate, 1e-3, sensitivity ? 1 : 10);
  const StretchOptions& own = curves.front().setup;
  for (int l = 0; l < kLevels; ++l) {
    levels[l].linearised = sensitivity && !levels[l].failed;
    if (!levels[l].converged && !levels[l].linearised) {
      // The chord steps do not settle, or step where the body blows up (the
      // finer level's Jacobian is far from the fit's): the whole fit there,
      // from the fitted parameters, whose steps Ceres shortens on a blow-up.
      std::vector<CreepCurve> refined = curves;
      for (CreepCurve& c : refined) c.setup = Refined(c.setup, kRefinements[l]);
      SimulationFitOptions plain = options;
      plain.discretisation = false;
      try {
        const SimulationFitSummary again = Fit(refined, plain, which, fit.values, lower, upper);
        *simulations += again.simulations;
        levels[l].iterations += again.iterations;
        levels[l].converged = again.fit.converged;
        levels[l].failed = !again.fit.converged;  // a fit that ran out, or failed at its start: unknown
        levels[l].values = again.fit.values;
        if (levels[l].failed) levels[l].failure = NotConverged(again.iterations);
      } catch (const SimulationError&) {
        levels[l].failed = true;
        levels[l].failure = "blows up";
      }
      if (levels[l].failed) std::fill(levels[l].values.begin(), levels[l].values.end(), NAN);
    }
    levels[l].refined = kRefinements[l].mesh != 1.0 ? "mesh" : "step";
    levels[l].resolution = RefinedResolution(own.resolution, kRefinements[l]);
    levels[l].dt_s = own.dt_s * kRefinements[l].step;
  }
  // Mesh sizes relative to the fit's: one over the resolution.
  for (int l = 0; l < 2; ++l) levels[l].size = double(own.resolution) / levels[l].resolution;
  const std::vector<double> h_mesh = {1.0, levels[0].size, levels[1].size};
  DiscretisationError out = CombineRefinements(fit.values, fit.sigmas, levels, h_mesh, {1.0, 0.5, 0.25},
                                               which == Which::kFem ? kFemMeshOrder : kNoTheory,
                                               which == Which::kFem ? kStepOrder : kNoTheory);
  out.resolution = own.resolution;
  out.dt_s = own.dt_s;
  out.simulations = *simulations - before;
  out.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

SimulationFitSummary Fit(const std::vector<CreepCurve>& curves, const SimulationFitOptions& options, Which which,
                         std::vector<double> p, const std::vector<double>& lower, const std::vector<double>& upper) {
  const auto start = std::chrono::steady_clock::now();
  if (curves.empty()) throw InputError("fit: no curves");
  int num_residuals = 0;
  for (const CreepCurve& c : curves) {
    if (c.time_s.size() != c.length_m.size() || c.time_s.size() < 3) {
      throw InputError("fit: " + c.label + ": needs at least 3 (time, length) samples");
    }
    num_residuals += static_cast<int>(c.time_s.size());
  }
  SimulationFitSummary out;
  out.start = p;
  std::atomic<int> simulations{0};
  const std::vector<double> scale = {std::max(std::abs(p[0]), 1e-12), std::max(std::abs(p[1]), 1e-12)};
  auto* cost = new CurveResiduals(&curves, which, options, lower, upper, scale, &simulations, num_residuals);
  std::vector<double> q = {p[0] / scale[0], p[1] / scale[1]};
  ceres::Problem problem;
  problem.AddResidualBlock(cost, nullptr, q.data());
  for (int i = 0; i < 2; ++i) {
    problem.SetParameterLowerBound(q.data(), i, lower[i] / scale[i]);
    problem.SetParameterUpperBound(q.data(), i, upper[i] / scale[i]);
  }
  ceres::Solver::Summary summary;
  SolveQuietly(&problem, options.max_iterations, &summary);
  out.iterations = static_cast<int>(summary.iterations.size());

  FitSummary& fit = out.fit;
  fit.names = which == Which::kFem ? std::vector<std::string>{"youngs_modulus_pa", "damping_s"}
                                   : std::vector<std::string>{"stiffness", "damping_coefficient"};
  p = {q[0] * scale[0], q[1] * scale[1]};
  fit.values = p;
  fit.points = num_residuals;
  fit.converged = summary.termination_type == ceres::CONVERGENCE;
  fit.termination = std::string(ceres::TerminationTypeToString(summary.termination_type)) + ": " + summary.message;
  fit.rmse = std::sqrt(2.0 * summary.final_cost / num_residuals);
  double mean = 0, ss_tot = 0;
  int n = 0;
  for (const CreepCurve& c : curves)
    for (double l : c.length_m) mean += l, ++n;
  mean /= n;
  for (const CreepCurve& c : curves)
    for (double l : c.length_m) ss_tot += (l - mean) * (l - mean);
  fit.r2 = ss_tot > 0 ? 1.0 - 2.0 * summary.final_cost / ss_tot : 0.0;

  // Covariance of the two parameters, back in physical units:
  // cov(p_i, p_j) = scale_i scale_j cov(q_i, q_j).
  std::vector<double> covariance = ScaledCovariance(&problem, q.data(), 2, summary.final_cost, num_residuals);
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j) covariance[2 * i + j] *= scale[i] * scale[j];
  SetUncertainties(covariance, 2, &fit);
  if (which == Which::kFem) {
    fit.youngs_modulus_pa = p[0];
    fit.youngs_modulus_sigma_pa = fit.sigmas[0];
  }
  if (options.discretisation && !fit.converged) {
    out.discretisation.not_estimated = kNotConvergedFit;
  } else if (options.discretisation) {
    out.discretisation =
        EstimateDiscretisation(curves, which, options, *cost, q, scale, fit, lower, upper, &simulations);
  }
  out.simulations = simulations;
  out.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

}  // namespace

double InterpolateLength(const StretchCurve& curve, double t) {
  const std::vector<double>& time = curve.time_s;
  if (t <= time.front()) return curve.length_m.front();
  if (t >= time.back()) return curve.length_m.back();
  const size_t i = std::upper_bound(time.begin(), time.end(), t) - time.begin();
  const double w = (t - time[i - 1]) / (time[i] - time[i - 1]);
  return (1.0 - w) * curve.length_m[i - 1] + w * curve.length_m[i];
}

std::vector<double> CreepFirstGuess(const CreepCurve& curve) {
  const double rest = curve.setup.specimen.length_m;
  const double final_elongation = curve.length_m.back() - rest;
  if (!(final_elongation > 0)) throw InputError("fit: " + curve.label + ": the sheet does not stretch");
  // Linear theory is proportional to 1/E: E0 = E_ref * theory(E_ref) / measured.
  StretchOptions reference = curve.setup;
  reference.youngs_modulus_pa = 1e5;
  const double e0 = 1e5 * LinearHangingElongation(HangingSheetOf(reference)) / final_elongation;
  // Damping: overshoot -> log decrement of the first swing; else rise time.
  const auto peak = std::max_element(curve.length_m.begin(), curve.length_m.end());
  const double overshoot = *peak - curve.length_m.back();
  double damping = 0.02;
  const double area = curve.setup.specimen.thickness_m * curve.setup.specimen.width_m;
  const double stiffness = e0 * area / rest;
  const double mass = curve.setup.load_kg + curve.setup.density_kg_m3 * area * rest / 3.0;
  const double omega = std::sqrt(stiffness / mass);
  if (overshoot > 0.02 * final_elongation) {
    const double decrement = std::log(final_elongation / overshoot);
    const double zeta = decrement / std::sqrt(4.0 * M_PI * M_PI + decrement * decrement);
    damping = 2.0 * zeta / omega;  // zeta = damping * omega / 2 for stiffness-proportional damping
  } else {
    for (size_t i = 0; i < curve.time_s.size(); ++i) {
      if (curve.length_m[i] - rest >= 0.632 * final_elongation) {
        damping = std::max(curve.time_s[i], 1e-4);  // Kelvin-Voigt: tau = c / k = damping
        break;
      }
    }
  }
  return {e0, damping};
}

// Sum of squared residuals at each parameter set, simulated in one batch;
// infinity where a run fails.
std::vector<double> Costs(const std::vector<CreepCurve>& curves, Which which,
                          const std::vector<std::array<double, 2>>& points, int threads, int* simulations) {
  std::vector<StretchOptions> runs;
  for (const auto& point : points) AddRuns(curves, which, point.data(), {}, &runs);
  const std::vector<StretchOutcome> outcomes = RunStretchBatch(runs, threads);
  *simulations += static_cast<int>(runs.size());
  std::vector<double> costs(points.size(), 0.0), residuals;
  for (const CreepCurve& c : curves) residuals.resize(residuals.size() + c.time_s.size());
  for (size_t k = 0; k < points.size(); ++k) {
    if (!AllOk(outcomes, k * curves.size(), curves.size())) {
      costs[k] = INFINITY;
      continue;
    }
    FillResiduals(curves, outcomes, k * curves.size(), residuals.data());
    for (double r : residuals) costs[k] += r * r;
  }
  return costs;
}

SimulationFitSummary FitCreepFem(const std::vector<CreepCurve>& curves, const SimulationFitOptions& options) {
  if (curves.empty()) throw InputError("fit: no curves");
  CheckRefinedResolutions(curves, options);
  std::vector<double> guess = {0.0, 0.0};
  for (const CreepCurve& c : curves) {
    const std::vector<double> g = CreepFirstGuess(c);
    guess[0] += g[0] / curves.size();
    guess[1] += g[1] / curves.size();
  }
  // A few starts: the length curve is not convex in the damping (the swing's
  // phase), so pick the best of a log grid around the analytic guess first.
  std::vector<std::array<double, 2>> starts;
  for (double factor : kDampingStartFactors) starts.push_back({guess[0], guess[1] * factor});
  int simulations = 0;
  const std::vector<double> costs = Costs(curves, Which::kFem, starts, options.threads, &simulations);
  const size_t best = std::min_element(costs.begin(), costs.end()) - costs.begin();
  SimulationFitSummary out =
      Fit(curves, options, Which::kFem, {starts[best][0], starts[best][1]}, {1e2, 1e-5}, {1e10, 10.0});
  out.start = guess;
  out.simulations += simulations;
  return out;
}

SimulationFitSummary FitPbdBridge(const std::vector<CreepCurve>& curves, const SimulationFitOptions& options) {
  CheckRefinedResolutions(curves, options);
  return Fit(curves, options, Which::kPbd, {0.5, 0.01}, {1e-3, 0.0}, {1.0, 1.0});
}

}  // namespace softlab
