#pragma once
// The world of one lumped robot, stepped by the caller: what EvaluateGait
// and TraceGait drive, and what tests and new controllers use directly.
// Built from an immutable RobotModel (which must outlive it) on one of two
// engines (RobotEngine): softlab-rigid (sim/src/rigid_tree.h) or Bullet; it
// owns every object of one simulation, so worlds on different threads share
// nothing.
//
// On Bullet, joints and actuators are constraints written in robot_world.cc (JointConstraint,
// ActuatorConstraint): locked motions are hard rows; springs and dampers are
// soft rows whose constraint-force mixing makes each solve an implicit
// (backward Euler) step of the spring-damper, so stiff joints stay stable at
// the step size and the forcing is exactly k x + c v in SI units; travel and
// length limits are one-sided rows.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <limits>
#include <memory>
#include <string>

#include "softlab/sim/robot.h"

namespace softlab {

/// Which engine simulates a lumped robot: Bullet's rigid bodies with
/// softlab's constraints (maximal coordinates, iterated impulses), or
/// softlab's own tree of rigid bodies in reduced coordinates with an exact
/// contact solve (sim/src/rigid_tree.h).
enum class RobotEngine { kBullet, kSoftlabRigid };

/// "bullet", "softlab-rigid".
const char* RobotEngineName(RobotEngine engine);
/// InputError naming both for any other name.
RobotEngine ParseRobotEngine(const std::string& name);

class RigidTree;  // sim/src/rigid_tree.h

/// Bullet's constraint solver for the kBullet engine: softlab's sequential
/// impulses (the default, below), or Bullet's direct mixed-LCP solver
/// (btMLCPSolver) with Dantzig's or Lemke's pivoting, measured beside the
/// others in bench/lumped_peer.
enum class BulletSolver { kSequentialImpulse, kDantzig, kLemke };

struct RobotWorldSettings {
  double dt_s{0.0005};        // step (s)
  int solver_iterations{10};  // sequential-impulse iterations per step (Bullet)
  RobotEngine engine{RobotEngine::kBullet};
  BulletSolver bullet_solver{BulletSolver::kSequentialImpulse};
};

class RobotWorld {
 public:
  RobotWorld(const RobotModel& model, const RobotWorldSettings& settings);
  ~RobotWorld();
  RobotWorld(const RobotWorld&) = delete;
  RobotWorld& operator=(const RobotWorld&) = delete;

  /// Switches actuator i on or off for the following steps; softlab-rigid
  /// also takes a switch within the next step, after `switch_after_s`
  /// (Bullet switches at the step's start).
  void SetActuator(int i, bool on, double switch_after_s = std::numeric_limits<double>::infinity());
  /// Advances one step of settings.dt_s.
  void Step();

  double time_s() const;
  /// Mass-weighted centre of all bodies (m).
  Eigen::Vector3d CenterOfMass() const;
  /// World position of marker i (m).
  Eigen::Vector3d MarkerPosition(int i) const;
  /// Body i's centre (m) and orientation.
  Eigen::Vector3d BodyPosition(int i) const;
  Eigen::Quaterniond BodyRotation(int i) const;
  /// Length of actuator i (m) and extension of joint i along its axis (m).
  double ActuatorLength(int i) const;
  double JointExtension(int i) const;
  /// Rotation vector of joint i's body b relative to body a, in a's joint frame (rad).
  Eigen::Vector3d JointRotation(int i) const;
  /// Sets body i's linear and angular velocity (for tests: an initial kick).
  void SetBodyVelocity(int i, const Eigen::Vector3d& linear_m_s, const Eigen::Vector3d& angular_rad_s);
  /// "" while the state is sound, else why the run blew up: a non-finite
  /// state, a body faster than max_speed_m_s or a joint pulled apart by more
  /// than max_joint_error_m.
  std::string CheckHealth(double max_speed_m_s, double max_joint_error_m) const;
  /// softlab-rigid's solver totals ("" for Bullet): steps, multiplier passes
  /// and Newton iterations per step, steps left above the tolerance.
  std::string SolverSummary() const;

 private:
  struct Impl;  // the Bullet objects
  std::unique_ptr<Impl> impl_;
  std::unique_ptr<RigidTree> tree_;
};

}  // namespace softlab
