#pragma once
// The hanging-weight stretch test (Rieffel et al., Figures 6 and 7): a sheet is
// clamped along its top edge, a weight hangs from its whole bottom edge, and its
// length (clamp to the mean height of the bottom edge) is recorded over time.
// Three bodies: `fem`, Bullet's FEM deformable world with the Stable Neo-Hookean
// force in SI units; `softlab-fem`, softlab's own FEM body (fem_body.h) with the
// same energy, Lame mapping and damping; and `pbd`, Bullet's classic
// position-based soft body whose link stiffness is a dimensionless number in
// (0, 1]. Self-weight is simulated.
// Used by `softlab stretch`, `softlab sweep`, the tests and bench/.

#include <string>
#include <vector>

#include "softlab/core/units.h"
#include "softlab/sim/elasticity.h"
#include "softlab/meshing/tet_mesh.h"

namespace softlab {

enum class StretchModel { kFem, kPbd, kSoftlabFem };

/// "fem", "pbd" or "softlab-fem".
const char* StretchModelName(StretchModel model);
/// Inverse of StretchModelName; throws InputError on anything else.
StretchModel ParseStretchModel(const std::string& name);
/// True for the bodies with a material in SI units (fem, softlab-fem).
bool IsFiniteElement(StretchModel model);

/// Every input of one stretch run; each default is documented once, here.
struct StretchOptions {
  StretchModel model{StretchModel::kFem};
  SpecimenSize specimen;             // thickness x width x length (m); default 0.5x5x20 cm
  double load_kg{0.01};              // mass hanging from the bottom edge (kg)
  double density_kg_m3{1070.0};      // sheet density (kg/m^3), silicone
  double gravity_m_s2{9.80665};      // standard gravity (m/s^2)

  // fem and softlab-fem: Stable Neo-Hookean force.
  double youngs_modulus_pa{69e3};    // small-strain Young's modulus (Pa)
  double poisson_ratio{0.45};        // small-strain Poisson ratio, in (-1, 0.5)
  double damping_s{0.02};            // stiffness-proportional (Rayleigh) damping time (s):
                                     // viscous stress = damping_s x elastic stress rate
  double solver_tolerance{1e-3};     // fem: relative residual of each step's linear solve
                                     // (M^-1 norm); softlab-fem: the step's last correction
                                     // relative to its displacement (FemBodyOptions::tolerance);
                                     // the static solution does not depend on it
  int solver_max_iterations{50};     // fem: conjugate-gradient iterations per step

  // pbd: Bullet classic soft body (position-based links).
  double pbd_stiffness{0.5};         // link stiffness kLST, dimensionless, in (0, 1]
  double pbd_damping{0.01};          // velocity damping kDP, dimensionless, in [0, 1]
  int pbd_iterations{4};             // position solver iterations per step

  // Time and discretisation.
  double duration_s{3.0};            // simulated time (s)
  double dt_s{0.005};                // time step (s)
  int resolution{6};                 // cells across the width; thickness and length
                                     // get as many as keep cells near-cubic
  bool stop_when_settled{false};     // end early once the length has settled
  double settle_tolerance{0.002};    // settled: length within this fraction of the elongation
  double settle_window_s{0.5};       // ... for at least this long (s)

  /// True if the options can run; otherwise false with the reason in *error.
  bool IsValid(std::string* error) const;
};

/// The finest sheet StretchOptions takes: cells across the width.
constexpr int kMaxSheetResolution = 64;

/// Cells of the sheet mesh for a specimen and a resolution (cells across the width).
BoxCells SheetCells(const SpecimenSize& specimen, int resolution);

/// The discretised sheet: mesh, lumped masses, clamped and loaded nodes.
/// Coordinates: x across the width, y through the thickness, z up; the clamped
/// top face is z = 0, the sheet hangs towards -z.
struct SheetModel {
  TetMesh mesh;
  std::vector<double> node_mass_kg;  // #V lumped masses: sheet (rho V / 4 per tet) + load
  std::vector<int> clamped;          // nodes of the top face (fixed: zero inverse mass)
  std::vector<int> bottom;           // nodes of the bottom face (load, length measure)
  double rest_length_m{0.0};
};

/// Builds the sheet of `options` (specimen, resolution, density, load).
SheetModel BuildSheetModel(const StretchOptions& options);

/// Length (m) of the sheet with node heights `z` (m): minus the mean z of the bottom nodes.
double SheetLength(const SheetModel& sheet, const std::vector<double>& z);

struct StretchCurve {
  std::vector<double> time_s;    // #samples, from 0
  std::vector<double> length_m;  // #samples, clamp to mean bottom edge (m)
};

struct StretchSummary {
  std::string model;                // "fem" or "pbd"
  double rest_length_m{0.0};
  double final_length_m{0.0};
  double elongation_m{0.0};         // final - rest
  double peak_length_m{0.0};        // largest length seen (m)
  double overshoot_m{0.0};          // peak - final (m), >= 0
  double settle_time_s{0.0};        // first time after which the length stays in the band
  bool settled{false};              // stayed in the band for at least settle_window_s
  bool stopped_early{false};        // ended before duration_s because it had settled
  double simulated_s{0.0};          // simulated time actually run (s)
  int steps{0};
  int nodes{0};
  int tets{0};
  int links{0};                     // pbd links (0 for fem)
  double iterations_per_step{0.0};  // softlab-fem: mean quasi-Newton iterations per step
  long fallbacks{0};                // softlab-fem: steps solved by projected Newton
  double wall_seconds{0.0};         // measured, not part of determinism
  // fem and softlab-fem (NaN for pbd):
  double analytic_elongation_m{0.0};      // linear-elastic bar theory
  double hyperelastic_elongation_m{0.0};  // the same bar with the Stable Neo-Hookean law
  /// One line: "fem 0.5x5x20cm: 204.3 mm (+4.31 mm), theory +4.21 mm, settled at 0.62 s".
  std::string BriefReport() const;
};

struct StretchResult {
  StretchCurve curve;
  StretchSummary summary;
  Eigen::MatrixX3d final_positions;  // #V by 3 node positions at the end (m)
};

/// Runs one stretch test. Throws InputError if !options.IsValid(), and
/// SimulationError if the simulation blows up (non-finite positions, an
/// inverted element, or a length beyond 5x the rest length): a blown-up run
/// never returns a curve. Deterministic: the same options give bit-identical
/// curves; independent calls may run on different threads at once.
StretchResult RunStretch(const StretchOptions& options);

/// The closed-form references' inputs for a set of options.
HangingSheet HangingSheetOf(const StretchOptions& options);

}  // namespace softlab
