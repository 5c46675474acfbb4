#pragma once
// The flags shared by `softlab evolve`, `replay` and `period-sweep`: which
// robot, which material, and how a gait is simulated and scored. Read as text
// (so units can be typed), converted to SI once.

#include <CLI/CLI.hpp>
#include <string>

#include "softlab/evolve/soft_gait.h"
#include "softlab/sim/gait.h"
#include "softlab/sim/robot.h"
#include "softlab/sim/soft_robot.h"

namespace softlab {

struct RobotFlags {
  std::string robot{"pneumatic"};
  std::string material;
  std::string dt;              // the GaitOptions defaults, filled in by Register
  int solver_iterations{0};
  std::string settle;
  int warmup_periods{0};
  int periods{0};
  // Soft robots:
  std::string body_model{"softlab-fem"};  // evolve's default; replay runs the genome's
  std::string fitness;
  int steps{0};
  int pbd_iterations{0};
  std::string control_dt;
  double softlab_fem_tolerance{0};  // SoftSimOptions' default, filled in by Register
  std::string reduced;              // --reduced: the trained reduced body (softlab reduce)

  /// Registers the flags, each with its unit and default.
  void Register(CLI::App* command);
  /// The robot (a name in data/robots/ or a path) with --material applied;
  /// `material_name` receives the material's name ("" without --material).
  RobotModel LoadModel(std::string* material_name) const;
  /// The scoring options; values not given on the command line come from `defaults`.
  GaitOptions ToGaitOptions(const GaitOptions& defaults = GaitOptions()) const;

  /// True if --robot names a soft robot ("softlab.soft_robot/1").
  bool IsSoft() const;
  /// The soft robot with --material applied (its pbd block replaces the file's).
  SoftRobotModel LoadSoftModel(std::string* material_name) const;
  /// The soft robot's simulation and scoring options; values not given on
  /// the command line come from `defaults`.
  SoftGaitOptions ToSoftGaitOptions(const SoftGaitOptions& defaults = SoftGaitOptions()) const;
  /// For the body `reduced`: reads --reduced, or else the file the options
  /// name (as given, or beside `genome_path`), for `model` (ReadReducedFile's
  /// checks), into options->sim.reduced, with its path and SHA-256; warns
  /// when the file differs from the one the options recorded. InputError for
  /// --reduced with another body, or the body reduced without a file.
  void AttachReducedBody(const SoftRobotModel& model, SoftGaitOptions* options,
                         const std::string& genome_path = "") const;

 private:
  CLI::App* command_{nullptr};
};

/// A score and the same gait's score at half the simulation step (the
/// controller's step kept): how `evolve` and `replay --check-step` tell a
/// gait's travel from the step's error. Past kStepTolerance the score is not
/// converged in the step.
constexpr double kStepTolerance = 0.03;
/// (halved - scored) / |scored| (|scored| floored at 1e-12 m).
double StepChange(double scored_m, double halved_m);
/// "+1.176 mm per period at the 0.5 ms step, +1.167 at 0.25 ms (-0.8%)"; scores in m, printed in mm.
std::string StepCheckText(double scored_m, double halved_m, double step_s, const std::string& unit);

/// A travel in millimetres, signed, to the micrometre ("+0.069").
std::string Millimetres(double metres);

/// Path of a robot: an existing file, else data/robots/<name>.json; InputError
/// listing the bundled robots otherwise.
std::string ResolveRobotPath(const std::string& name_or_path);

}  // namespace softlab
