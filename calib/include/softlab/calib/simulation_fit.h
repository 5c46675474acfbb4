#pragma once
// Fits that run the stretch simulation inside Ceres: a material's Young's
// modulus and damping from hanging-weight (creep) curves with the FEM model,
// and the position-based model's dimensionless stiffness and damping so that
// it reproduces a curve (the simulator bridge). Numeric central differences;
// each evaluation simulates every specimen, in parallel; parameters bounded.

#include <string>
#include <vector>

#include "softlab/calib/discretisation.h"
#include "softlab/calib/tensile_fit.h"
#include "softlab/sim/stretch.h"

namespace softlab {

/// One measured curve and the simulation setup that reproduces its test.
struct CreepCurve {
  std::string label;            // file name, for messages
  StretchOptions setup;         // specimen, load, density, model settings; E and damping are fitted
  std::vector<double> time_s;   // #samples, increasing
  std::vector<double> length_m; // #samples
};

struct SimulationFitOptions {
  int threads{0};               // 0 = all cores
  int max_iterations{25};       // Levenberg-Marquardt iterations
  double relative_step{1e-2};   // numeric-derivative step, relative to each parameter
  bool discretisation{true};    // estimate the discretisation error (calib/discretisation.h)
};

struct SimulationFitSummary {
  FitSummary fit;               // names, values, sigmas, correlation, RMSE (m), R^2, termination
  int simulations{0};           // stretch runs made
  int iterations{0};            // Ceres iterations
  double wall_seconds{0.0};
  std::vector<double> start;    // the first guess
  DiscretisationError discretisation;  // of fit.values, when options.discretisation
};

/// First guess for (E, damping) from a curve: E from the final elongation by
/// the linear bar theory (load plus self-weight); damping from the Kelvin-Voigt
/// rise time (63% of the final elongation) when the curve does not overshoot,
/// else from the logarithmic decrement of the first swing.
std::vector<double> CreepFirstGuess(const CreepCurve& curve);

/// Fits E (Pa) and damping (s) of a finite-element body to all curves at
/// once: softlab-fem where the curves' setup.model says so, else Bullet's
/// `fem`. `fem` runs exactly setup.solver_max_iterations CG iterations per
/// step (no early stop) and softlab-fem solves each step to 1e-6, so the
/// curve is a smooth function of the parameters; a multi-start over the
/// damping (0.5x to 8x the analytic guess) picks the start. The
/// discretisation estimate refits at 1.5x and 2x the curves' resolution and
/// at half and a quarter of their step (formal orders 2 in the mesh size,
/// linear tets, and 1 in the step, backward Euler); Bullet's fem runs as
/// many more CG iterations as its mesh is finer. A level where the chord
/// steps do not settle is fitted again in full from the fitted values.
SimulationFitSummary FitCreepFem(const std::vector<CreepCurve>& curves, const SimulationFitOptions& options);

/// Fits the `pbd` model's link stiffness (0, 1] and damping coefficient [0, 1]
/// to all curves at once, at each curve's resolution, dt and iterations. The
/// discretisation estimate refits as for FitCreepFem, but position-based
/// dynamics has no convergence theory: its parameters hold only at the
/// settings they were fitted at, and the systematic parts are how far they
/// move off them (kSensitivity), with nothing extrapolated: one linearised
/// (Gauss-Newton) step at each level, since they move so far that chord
/// steps do not settle and a refit would cost several times the bridge.
SimulationFitSummary FitPbdBridge(const std::vector<CreepCurve>& curves, const SimulationFitOptions& options);

/// Linear interpolation of (time, length) at `t` (clamped at the ends).
double InterpolateLength(const StretchCurve& curve, double t);

}  // namespace softlab
