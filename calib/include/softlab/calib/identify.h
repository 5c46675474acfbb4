#pragma once
// Identification of a robot from its motion capture (`softlab identify`):
// the parameters the material tests cannot give as scales on the robot
// model (RobotScales), fitted with Ceres to the recorded marker trajectories
// of several trials at once, the simulator in the loop. A lumped robot
// (robot.h, on softlab-rigid): ground friction, actuator force and rise time,
// the joint springs' stiffness and damping through the material. A soft
// robot (soft_robot.h, on its trials' body, softlab-fem by default): ground
// friction, the SMA wires' pull and heating and cooling times, the
// material's Young's modulus and damping time.
//
// Each trial is one gait run on the real robot and its log: the lumped
// robot's open-loop gait, or a soft robot's spiking controller. The fit:
//   - aligns each log in time by the validator (validate/compare.h) on the
//     current model, and holds that lag while Ceres runs; it re-aligns on the
//     fitted model and fits again until no lag moves by a tenth of a frame
//     (at most `alignments` times);
//   - at every evaluation simulates each trial's gait on the scaled robot,
//     registers the measured markers onto the simulated ones by the best
//     rigid motion (Umeyama, the validator's registration) and takes the
//     aligned minus simulated positions of every marker sample as residuals
//     (gapped samples contribute zero);
//   - differentiates by forward differences in the log of each scale (all
//     trials and perturbed points in one parallel batch; deterministic on any
//     thread count), with the scales bounded to [kMinScale, kMaxScale];
//   - fits from several starts (every scale at 1, 0.6 and 1.6) and keeps the
//     best (stick and slip make the cost rough: a fit from one start can end
//     in a valley that fits clearly worse than the truth's);
//   - reports the sigmas from the Jacobian at the fit ((J^T J)^-1 times the
//     residual variance) and the correlation matrix, and names every
//     parameter the data cannot tell apart: one the trials do not change
//     with (a zero Jacobian column; left out of the covariance, its sigma
//     unknown), |correlation| > 0.95 with another, or a sigma larger than its value;
//   - estimates the discretisation error of the scales (calib/discretisation.h):
//     chord refits at half and a quarter of each trial's simulation step
//     (the controller's step kept; formal order 1, backward Euler) and, for
//     a soft robot given the same robot on two finer meshes, on those
//     (formal order 2), with the lags held.

#include <string>
#include <vector>

#include "softlab/calib/discretisation.h"
#include "softlab/calib/tensile_fit.h"
#include "softlab/evolve/soft_gait.h"
#include "softlab/sim/gait.h"
#include "softlab/sim/robot.h"
#include "softlab/sim/soft_robot.h"
#include "softlab/validate/mocap.h"
#include "softlab/validate/synthetic_log.h"

namespace softlab {

enum class RobotParameter { kFriction, kForce, kStiffness, kDamping, kDelay, kHeating, kCooling };

/// "friction", "force", "stiffness", "damping", "delay" (the lumped
/// actuators' rise time), "heating" and "cooling" (the SMA wires' time constants).
const char* RobotParameterName(RobotParameter parameter);
/// The parameters of a comma-separated list; InputError naming an unknown
/// one, one named twice, or one the robot (soft or not) does not have.
std::vector<RobotParameter> ParseRobotParameters(const std::string& list, bool soft = false);

/// The lag searched by default (s): a log may start well before the robot
/// does, whatever the gait's period.
constexpr double kDefaultMaxLag = 2.0;

/// Forward-difference steps in the log of a scale. A soft robot's
/// controller switches its wires at whole control steps, so its trajectories
/// move in small jumps with a parameter: its step spans several of them.
constexpr double kLumpedStep = 1e-3;
constexpr double kSoftStep = 2e-2;

constexpr double kMinScale = 0.05;
constexpr double kMaxScale = 20.0;

/// A soft robot's gait: its controller's genes and how it runs (the scored
/// steps are extended to cover the log).
struct SoftTrialGait {
  SnnOptions snn;
  std::vector<double> genes;
  SoftGaitOptions options;
};

struct IdentifyTrial {
  std::string label;
  std::string log_file;   // named in the result with its SHA-256
  std::string log_sha256;
  MocapData measured;
  Gait gait;              // a lumped robot's gait
  GaitOptions options;    // how the gait runs; the periods are extended to cover the log
  SoftTrialGait soft;     // a soft robot's gait

  /// The period the validator aligns the trial with: the lumped gait's; a
  /// soft robot's closed-loop gait has none (0).
  double period_s() const { return soft.genes.empty() ? gait.period_s : 0.0; }
};

struct IdentifyOptions {
  std::vector<RobotParameter> parameters{RobotParameter::kFriction, RobotParameter::kForce,
                                         RobotParameter::kStiffness};
  double max_lag_s{-1.0};       // the validator's bound (< 0: kDefaultMaxLag, or one period if longer)
  int alignments{3};            // re-alignments of the lags at most
  int max_iterations{30};       // Ceres iterations per start
  double relative_step{-1.0};   // forward differences, in the log of each scale; < 0: kLumpedStep
                                // or kSoftStep
  bool several_starts{true};    // also fit from every scale at 0.6 and at 1.6 of the model's
  bool discretisation{true};    // estimate the discretisation error of the scales
  int threads{0};               // 0 = all cores
};

struct IdentifyResult {
  RobotScales scales;               // fitted
  FitSummary fit;                   // names, values (the scales), sigmas, correlation, RMSE (m)
  std::vector<std::string> not_identifiable;  // one line per parameter the data cannot tell apart
  std::vector<double> rmse_before_m;  // per trial, on the model as given
  std::vector<double> rmse_after_m;   // per trial, on the fitted model
  std::vector<double> lag_s;          // per trial, the final alignment
  std::vector<MocapData> simulated_before;  // per trial, the simulated markers on the model as given
  std::vector<MocapData> simulated_after;   // and on the fitted model
  DiscretisationError discretisation;  // of the scales, when options.discretisation
  int simulations{0};
  int starts{0};                      // fits started
  int iterations{0};                  // Ceres iterations in all
  double seconds{0.0};
};

/// Fits; InputError for no trials, no parameters, a parameter the robot does
/// not have, a log whose markers do not match the robot's, or a trial whose
/// gait blows up on the model as given.
IdentifyResult IdentifyRobot(const RobotModel& model, const std::vector<IdentifyTrial>& trials,
                             const IdentifyOptions& options);
/// `finer_meshes`: none, or the same robot on two finer meshes (finer
/// first) for the mesh part of the discretisation estimate; InputError if
/// they differ from `model` in anything but the mesh (its markers and
/// muscles), or are not finer.
IdentifyResult IdentifyRobot(const SoftRobotModel& model, const std::vector<IdentifyTrial>& trials,
                             const IdentifyOptions& options, const std::vector<SoftRobotModel>& finer_meshes = {});

/// A mesh's size: the cube root of its mean tet volume (m).
double MeshSize(const TetMesh& mesh);

/// The scales of `parameters` that `scales` holds, in that order, and back.
std::vector<double> ScalesOf(const RobotScales& scales, const std::vector<RobotParameter>& parameters);
RobotScales WithScales(const std::vector<RobotParameter>& parameters, const std::vector<double>& values);

/// The simulated markers of a trial on `model`, as motion capture at the log's
/// rate over the log's duration (markers named as the robot's).
MocapData SimulatedLog(const RobotModel& model, const IdentifyTrial& trial);
MocapData SimulatedLog(const SoftRobotModel& model, const IdentifyTrial& trial);

/// A trial with a known answer: the gait run on `model` scaled by `truth`
/// (with `options`) and recorded at `rate_hz` as `degradation` says (a lead,
/// noise, dropouts), as `softlab synthesize mocap` records its stand-ins.
IdentifyTrial StandInTrial(const RobotModel& model, const RobotScales& truth, const Gait& gait,
                           const GaitOptions& options, double rate_hz, const LogDegradation& degradation,
                           const std::string& label);
IdentifyTrial StandInTrial(const SoftRobotModel& model, const RobotScales& truth, const SoftTrialGait& gait,
                           double rate_hz, const LogDegradation& degradation, const std::string& label);

}  // namespace softlab
