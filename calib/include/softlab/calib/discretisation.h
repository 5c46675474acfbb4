#pragma once
// The discretisation error of a fit with a simulator in the loop. A fit's
// parameters are exact only for the mesh and the step it simulated with;
// data made by a finer body, or by a real sheet, are matched by other
// values. After the fit converges, softlab repeats it, once, at two finer
// meshes and at two smaller steps, and estimates from each three-level
// sequence the error of the fitted value (Richardson extrapolation with the
// observed order, and the safety factors of Roache's grid convergence index:
// 1.25 for a three-level study that converges monotonically, 3 where it
// barely converges or does not). The change is reported as a systematic uncertainty beside the
// statistical sigma; the total is their quadrature sum.
//
// Each repeated fit starts at the converged parameters and takes chord
// (frozen-Jacobian Gauss-Newton) steps on the finer level's residuals, the
// Jacobian the fit's own at its optimum: one simulation per curve and level
// a step, all levels in one parallel batch, a few steps in all.

#include <Eigen/Dense>

#include <array>
#include <functional>
#include <string>
#include <vector>

#include "softlab/core/json.h"

namespace softlab {

/// How a three-level sequence behaves.
enum class ConvergenceRegime {
  kAsymptotic,   // monotone, observed order within half the formal order of it
  kOffOrder,     // monotone, but the order is far from the formal one (or the last change vanishes)
  kOscillating,  // the changes flip sign: no extrapolation
  kDiverging,    // monotone, but the changes do not shrink: no extrapolation
  kConverged,    // the changes are below the resolution of the refits
  kSensitivity,  // a body without a convergence theory: the largest change, no limit
  kFailed,       // a refit failed (it blew up or did not converge): unknown
};
const char* ConvergenceRegimeName(ConvergenceRegime regime);

struct ConvergenceEstimate {
  double error{0.0};       // signed: the extrapolated limit minus the coarsest value (NaN: no limit)
  double order{NAN};       // observed order (NaN where it cannot be estimated)
  double systematic{0.0};  // the coarsest value's uncertainty: safety factor x |error|
  ConvergenceRegime regime{ConvergenceRegime::kConverged};
};

/// The error of the value at h[0] from values at sizes h[0] > h[1] > h[2]
/// (a mesh size or a step), for a method of `formal_order`. Changes below
/// `resolution` (what the refits resolve) count as converged. A monotone
/// sequence: the order is solved from the ratio of the two changes
/// (bisection), the limit extrapolated from the finer two with the order
/// clamped to [0.25, formal_order] (a smaller order extrapolates farther),
/// and the safety factor is 1.25, or 3 where the order was raised to 0.25;
/// its regime is asymptotic where the order is within half the formal order
/// of it, else off-order. Oscillating, converged, or a last change below the
/// resolution: 3 x the largest change from the coarsest value, with the
/// finest value as the limit where the last change vanishes, none where the
/// changes flip sign, and 0 where all are below the resolution. Changes that
/// do not shrink (as for an order below 0.01): diverging, no limit, and 3 x
/// the distance to the limit at order 0.25.
ConvergenceEstimate EstimateConvergence(const std::array<double, 3>& h, const std::array<double, 3>& values,
                                        double formal_order, double resolution);

/// Why an asked-for estimate is not made: refits from an unconverged fit
/// would measure the optimiser's remaining steps, not the discretisation.
inline constexpr const char* kNotConvergedFit =
    "the fit did not converge, and refits from it would measure the optimiser's remaining steps";

/// A failed full refit's reason: "not converged in N iterations".
std::string NotConverged(int iterations);

/// One refinement of a fit: the fit repeated at a finer mesh or a smaller step.
struct RefinedFit {
  std::string refined;          // "mesh" or "step"
  int resolution{0};            // the mesh's resolution (0 where the fit has none)
  double dt_s{0.0};             // the simulation step
  std::vector<double> values;   // the parameters refitted there
  int iterations{0};            // chord steps taken
  bool converged{false};        // the last step moved every parameter by less than the tolerance
  bool failed{false};           // the refit failed (values NaN), for the reason in `failure`
  std::string failure;          // "blows up", or "not converged in N iterations" for a full refit
  bool linearised{false};       // one chord step only, by choice (a sensitivity, not a refit)
  double size{1.0};             // the mesh size relative to the fit's (1 for a step level)
};

/// The discretisation error of a fit's parameters.
struct DiscretisationError {
  bool estimated{false};
  std::string not_estimated;          // asked for but not made: why (the fit did not converge)
  int resolution{0};                  // the fit's own mesh resolution (0 where none)
  double dt_s{0.0};                   // and step: the reported values are the fit at these
  std::vector<RefinedFit> levels;     // mesh levels first (finer, finest), then step levels
  std::vector<ConvergenceEstimate> mesh, step;  // per parameter
  std::vector<double> systematic;     // per parameter: hypot(mesh, step) systematic parts
  std::vector<double> total;          // per parameter: hypot(statistical sigma, systematic)
  std::vector<double> extrapolated;   // per parameter: value + mesh error + step error (NaN: no limit)
  int simulations{0};                 // simulations the estimate took
  double wall_seconds{0.0};
};

/// Residuals at refinement levels: points[j] is level levels[j]'s
/// parameters; fills (*residuals)[j], or leaves it empty where a run fails.
using LevelResiduals =
    std::function<void(const std::vector<int>& levels, const std::vector<std::vector<double>>& points,
                       std::vector<std::vector<double>>* residuals)>;

/// Chord refits at `levels` levels at once from `values`, with the fit's
/// Jacobian (residuals x parameters, in the parameters' own coordinates) at
/// its optimum. Parameters stay within [lower, upper]. A level is done when a
/// step moves every parameter by less than `tolerance` times its sigma, or
/// 1e-4 of its value where that is larger (or the sigma unknown), or by
/// less than a hundredth of its distance from `values`; at most
/// `max_iterations` steps. A level whose run fails is marked failed, its
/// values NaN.
std::vector<RefinedFit> ChordRefits(const Eigen::MatrixXd& jacobian, const std::vector<double>& values,
                                    const std::vector<double>& sigmas, const std::vector<double>& lower,
                                    const std::vector<double>& upper, int levels, const LevelResiduals& evaluate,
                                    double tolerance = 1e-3, int max_iterations = 10);

/// The estimate from refits at two mesh levels (sizes h_mesh[1..2] relative
/// to the fit's h_mesh[0]; none when h_mesh is empty) and two step levels,
/// `levels` holding them in that order, for methods of formal orders
/// `mesh_order` and `step_order`; with orders of 0 (no convergence theory),
/// each part is the largest change (kSensitivity) and nothing is
/// extrapolated. A part with a failed level is unknown (NaN).
DiscretisationError CombineRefinements(const std::vector<double>& values, const std::vector<double>& sigmas,
                                       std::vector<RefinedFit> levels, const std::vector<double>& h_mesh,
                                       const std::vector<double>& h_step, double mesh_order, double step_order,
                                       double tolerance = 1e-3);

/// For a terminal, a line per parameter: the value, its statistical sigma,
/// the systematic part (mesh and step, with the observed orders), the total
/// and the extrapolated value; then a line with the refits and their cost.
/// Not estimated: the line saying why, or nothing when it was not asked for.
std::string DiscretisationReport(const DiscretisationError& error, const std::vector<std::string>& names,
                                 const std::vector<double>& values, const std::vector<double>& sigmas);

/// The "discretisation" block of material.json and of a fitted robot's
/// identification (docs/formats.md), parameters named by `names`; null when
/// not estimated. No wall time: the block is the same on every run.
Json DiscretisationJson(const DiscretisationError& error, const std::vector<std::string>& names);

}  // namespace softlab
