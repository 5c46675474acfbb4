#pragma once
// Open-loop gaits of a lumped robot (the paper's Section 2.2): a period and,
// for each actuator, the fractions of the period at which it switches on and
// off. EvaluateGait scores one gait by the forward (+x) travel of the robot's
// centre of mass per period; TraceGait records its markers and bodies for
// replay, validation and video. Each call builds its own world (GaitOptions::model) from
// the immutable model, so calls run in parallel and reproduce exactly.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "softlab/sim/robot.h"
#include "softlab/sim/robot_world.h"

namespace softlab {

struct Gait {
  double period_s{1.0};
  std::vector<double> on_fraction;   // #actuators, each in [0, 1)
  std::vector<double> off_fraction;  // #actuators, each in [0, 1); on == off: never on
};

/// Whether actuator i is on at `gait_time_s` after the gait started: the
/// phase t/T mod 1 lies in [on, off), wrapping past 1 when off < on.
bool IsActuatorOn(const Gait& gait, int actuator, double gait_time_s);
/// The time from `gait_time_s` to actuator i's next switch (s); before the
/// gait starts (negative times), to its first; infinity if it never switches.
double TimeToSwitch(const Gait& gait, int actuator, double gait_time_s);
/// The default step of an engine: 4 ms for softlab-rigid, 0.5 ms for Bullet.
double DefaultGaitStep(RobotEngine engine);

struct GaitOptions {
  RobotEngine model{RobotEngine::kSoftlabRigid};  // the engine (robot_world.h)
  double dt_s{0.004};          // step; see docs/robots.md for the convergence study behind it
  int solver_iterations{10};   // Bullet's sequential-impulse iterations per step
  double settle_s{0.3};        // actuators off while the robot comes to rest on the ground
  int warmup_periods{1};       // gait periods run but not scored (start-up transient)
  int periods{2};              // scored periods
  double max_speed_m_s{10.0};  // faster than this is a blow-up
  double max_joint_error_m{0.005};  // a joint pulled apart by more is a blow-up

  /// Duration of one evaluation (s).
  double duration_s(const Gait& gait) const { return settle_s + (warmup_periods + periods) * gait.period_s; }
  bool IsValid(std::string* error) const;
};

struct GaitResult {
  bool failed{false};
  std::string failure;           // why, when failed
  double distance_m{0.0};        // +x travel of the centre of mass over the scored periods
  double distance_per_period_m{0.0};  // the fitness
  double lateral_m{0.0};         // y drift over the scored periods
  double simulated_s{0.0};
  long steps{0};
  std::string solver;            // softlab-rigid's solver totals (RobotWorld::SolverSummary)
};

/// Throws InputError unless the gait has one switching pair per actuator,
/// fractions in [0, 1) and a positive finite period.
void CheckGait(const RobotModel& model, const Gait& gait);

/// Simulates settle, warm-up and scored periods; never throws on a blow-up
/// (the result says failed and why).
GaitResult EvaluateGait(const RobotModel& model, const Gait& gait, const GaitOptions& options);

struct BodyPose {
  Eigen::Vector3d position_m{0, 0, 0};
  Eigen::Quaterniond rotation{1, 0, 0, 0};
};

struct GaitTrace {
  std::vector<double> time_s;                       // #samples, from the start of the run
  std::vector<std::vector<Eigen::Vector3d>> markers;  // #samples x #markers (m)
  std::vector<std::vector<BodyPose>> bodies;          // #samples x #bodies
  std::vector<std::vector<bool>> actuators_on;        // #samples x #actuators
  GaitResult result;
};

/// The run of EvaluateGait, sampled at exactly `sample_rate_hz` (t = 0 included; between steps interpolated).
/// Sampling stops where a blow-up is detected.
GaitTrace TraceGait(const RobotModel& model, const Gait& gait, const GaitOptions& options, double sample_rate_hz);

/// trace.csv, the file `softlab validate` compares with motion capture:
/// header time_s,<marker>_x,<marker>_y,<marker>_z,... (s and m), one row per sample.
std::string TraceCsv(const RobotModel& model, const GaitTrace& trace);

/// The same file for any robot: `names` (#markers) and, per sample, the time
/// (s) and the markers' positions (#samples x #markers, m).
std::string MarkerTraceCsv(const std::vector<std::string>& names, const std::vector<double>& time_s,
                           const std::vector<std::vector<Eigen::Vector3d>>& markers);

/// The paper's Figure 5: the gait with its whole period scaled by each of
/// `scales` (every actuator switching at the same fractions), one result per
/// scale, run on `threads` threads (0 = all cores), identical for any count.
std::vector<GaitResult> SweepPeriod(const RobotModel& model, const Gait& gait, const GaitOptions& options,
                                    const std::vector<double>& scales, int threads);

}  // namespace softlab
