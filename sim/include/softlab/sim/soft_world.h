#pragma once
// One simulation of a SoftRobotModel on the ground z = 0 with Coulomb
// friction, in one of three bodies: softlab's own FEM body (fem_body.h,
// Stable Neo-Hookean in SI units, contact and friction inside its implicit
// step), Bullet's FEM deformable body (the same energy; ground by projection
// after each step) or Bullet's position-based body (links on the tet edges,
// with the material's calibrated pbd block). The SMA muscles of soft_robot.h
// act as forces on their anchor nodes (links in pbd). The world owns its
// objects: worlds on different threads are independent, and the same model,
// options and commands give bit-identical runs.
// Used by the caterpillar's controller (evolve/), replay and the tests.

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "softlab/sim/fem_body.h"
#include "softlab/sim/reduced_body.h"
#include "softlab/sim/soft_robot.h"

namespace softlab {

enum class SoftBodyKind { kPbd, kFem, kSoftlabFem, kReduced };

/// "pbd", "fem", "softlab-fem" or "reduced" (reduced_body.h, trained on
/// softlab-fem); ParseSoftBodyKind throws InputError on anything else.
const char* SoftBodyKindName(SoftBodyKind kind);
SoftBodyKind ParseSoftBodyKind(const std::string& name);

struct SoftSimOptions {
  SoftBodyKind body{SoftBodyKind::kPbd};
  double dt_s{0.0};            // step (s); 0 = the pbd block's calibration step (pbd), 1 ms (fem),
                               // 10 ms (softlab-fem)
  int pbd_iterations{0};       // position-solver iterations; 0 = the pbd block's
  double fem_tolerance{1e-4};  // FEM: relative residual of each step's linear solve
  int fem_iterations{300};     // FEM: conjugate-gradient iterations per step (at most); fewer
                               // leave a residual that moves a free body's centre of mass
  double softlab_fem_tolerance{1e-2};  // softlab-fem: FemBodyOptions::tolerance
  std::shared_ptr<const ReducedBodyModel> reduced;  // reduced: the trained body (softlab reduce); its step
                                                     // (dt_s 0) or any other, the robot's friction and material
  double max_speed_m_s{5.0};   // a node faster than this is a blow-up

  bool IsValid(std::string* error) const;
};

/// The step `options` resolve to for `model` (s).
double SoftStep(const SoftRobotModel& model, const SoftSimOptions& options);

/// The softlab-fem body of `model` at step dt_s: on the ground z = 0 with
/// the model's friction, under gravity, its material's E, nu and damping.
std::shared_ptr<const FemBodyModel> SoftFemBodyModel(const SoftRobotModel& model, double dt_s, double tolerance);

class SoftRobotWorld {
 public:
  /// Throws InputError if the options are invalid, or if the position-based
  /// body is asked for and the material has no pbd block.
  SoftRobotWorld(const SoftRobotModel& model, const SoftSimOptions& options);
  ~SoftRobotWorld();
  SoftRobotWorld(const SoftRobotWorld&) = delete;
  SoftRobotWorld& operator=(const SoftRobotWorld&) = delete;

  /// Heats (true) or cools muscle m from the next step on.
  void SetMuscle(int m, bool on);
  /// One step: muscle heat and tension, then Bullet.
  void Step();

  double time_s() const;
  double dt_s() const;
  long steps() const;
  int num_nodes() const;

  double MuscleLength(int m) const;   // distance of its embedded ends (m)
  double MuscleHeat(int m) const;     // in [0, 1]
  double MuscleTension(int m) const;  // applied in the last step (N)
  bool MuscleOn(int m) const;

  Eigen::MatrixX3d NodePositions() const;  // #V by 3 (m)
  Eigen::Vector3d CenterOfMass() const;
  double LeadingEdgeX() const;             // x of the body's mean over the leading-edge box (m)
  Eigen::Vector3d MarkerPosition(int k) const;  // the embedded marker point (m)

  /// "" while healthy; else what blew up, with the node and the time: a
  /// non-finite position, a node faster than max_speed_m_s, a node 5 mm
  /// into the ground, or (FEM) an inverted element.
  std::string CheckHealth() const;

  /// softlab-fem: the solver's running totals (iterations, fallbacks); else nullptr.
  const FemTotals* SolverTotals() const;
  /// reduced: the body itself (its Newton iterations); else nullptr.
  const ReducedBody* Reduced() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Samples of a run, for replay's trace and video.
struct SoftSamples {
  std::vector<double> time_s;                         // #samples (s)
  std::vector<std::vector<Eigen::Vector3d>> markers;  // #samples x #markers (m)
  std::vector<Eigen::MatrixX3d> nodes;                // #samples of #V by 3 (m)
  std::vector<std::vector<double>> heat;              // #samples x #muscles, in [0, 1]

  /// Appends the world's present state.
  void Add(const SoftRobotModel& model, const SoftRobotWorld& world);
};

}  // namespace softlab
