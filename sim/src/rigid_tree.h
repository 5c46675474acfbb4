#pragma once
// softlab's own engine for lumped robots (`--model softlab-rigid`): the
// robot's bodies as a tree of rigid bodies in reduced coordinates, so joints
// hold exactly, and one implicit step per time step:
//   - coordinates: per connected group of bodies its centre of mass and the
//     orientation of its root body, then per joint its own coordinates: the slide
//     along the axis of a prismatic_spherical joint, and the rotation of body b
//     relative to body a as successive rotations about the joint's x (twist),
//     y and z (bending). Fixed joints have none. The root of a group is the
//     body whose farthest joint is fewest joints away (the tree's centre).
//     With the centre of mass as coordinates the mass matrix has no terms
//     between it and the rest, so internal forces (springs, actuators) cannot
//     move it: without friction a gait goes nowhere, to roundoff.
//   - springs and dampers act on those coordinates, exactly k q + c dq/dt, and
//     are integrated by backward Euler (linear in the step's velocity, so the
//     step is exact for them); the actuators' restoring springs likewise on
//     their length, linearised in the step.
//   - the pneumatic force follows the valve through its first-order lag
//     exactly, and a valve that switches within a step acts for the part of
//     the step it is open (the step's mean pressure): switching is not
//     rounded to the step.
//   - contact: every box touches through spheres at its corners (as the
//     Bullet world does), on the ground z = 0 and on the bodies it is not
//     joined to. Each contact is a Signorini condition on the position at the
//     step's end and Coulomb friction (static = dynamic), solved by an
//     augmented Lagrangian (method of multipliers, its friction bound the
//     normal multiplier) around a semismooth Newton solve with a line search
//     on its convex objective; travel limits of joints and actuators are
//     one-sided rows of the same solve. A contact that sticks does not slide
//     (to the tolerance). Where a contact flips between sticking and sliding
//     from pass to pass, the multiplier update is relaxed. The Newton matrix
//     is built once a step, as one rank update of every body's mass and
//     contact stiffness on its twist, and then changed only for the rows
//     whose state changes (and the bodies they touch). A step that ends
//     with a row still beyond the tolerance after max_passes is counted.
//   - the inertia (mass matrix, Coriolis and gyroscopic terms) and gravity
//     are taken at the start of the step.
// Deterministic: no threads, no unordered containers.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "softlab/sim/robot.h"

namespace softlab {

struct RigidTreeOptions {
  double dt_s{0.004};
  double velocity_tolerance_m_s{1e-6};  // multipliers settled: no contact row violated by more
  int max_passes{50};                   // multiplier updates per step
};

/// Totals of the contact solve over a run.
struct RigidTreeTotals {
  long steps{0};
  long passes{0};          // multiplier updates
  long newton{0};          // Newton iterations
  long unconverged{0};     // steps that ended with a row still violated beyond the tolerance
};

class RigidTree {
 public:
  /// InputError if the joints close a loop.
  RigidTree(const RobotModel& model, const RigidTreeOptions& options);

  /// The valve of actuator i: `on` from the start of the next step, switching
  /// over after `switch_after_s` (if less than the step).
  void SetActuator(int i, bool on, double switch_after_s);
  void Step();

  double time_s() const { return time_s_; }
  Eigen::Vector3d CenterOfMass() const;
  Eigen::Vector3d MarkerPosition(int i) const;
  Eigen::Vector3d BodyPosition(int i) const { return pose_[i].translation(); }
  Eigen::Quaterniond BodyRotation(int i) const { return Eigen::Quaterniond(pose_[i].linear()); }
  double ActuatorLength(int i) const;
  double JointExtension(int i) const;
  Eigen::Vector3d JointRotation(int i) const;
  /// The generalised velocity nearest (least squares over every body's
  /// linear and angular velocity) to body i moving as given and every other
  /// body as it moves now.
  void SetBodyVelocity(int i, const Eigen::Vector3d& linear_m_s, const Eigen::Vector3d& angular_rad_s);
  std::string CheckHealth(double max_speed_m_s) const;
  const RigidTreeTotals& totals() const { return totals_; }

 private:
  // One coordinate of a joint: a slide along, or a rotation about, axis x, y
  // or z of the frame reached so far along the joint.
  struct Dof {
    bool slide{false};
    int axis{0};          // 0, 1, 2: x, y, z of the frame reached so far
    double sign{1.0};     // -1 when the tree runs from the joint's body b to its body a
    int coordinate{0};    // index into coordinates_
    int velocity{0};      // index into velocity_
    double stiffness{0.0};
    double damping{0.0};
  };
  // A body and the joint that connects it to its parent in the tree.
  struct Link {
    int body{-1};
    int parent{-1};                  // -1: a root
    int group{0};                    // its group of joined bodies
    int root_velocity{0};            // its group's first velocity (the root's 6, then the joint coordinates)
    Eigen::Isometry3d parent_to_joint{Eigen::Isometry3d::Identity()};  // in the parent's body frame
    Eigen::Isometry3d joint_to_body{Eigen::Isometry3d::Identity()};    // after the joint's motion
    std::vector<Dof> dofs;
    std::vector<int> path;           // velocity indices moving this body: its group's, contiguous
  };
  struct Sphere {
    int body;
    Eigen::Vector3d local;           // centre, in the body frame
  };
  // A constraint row block: one contact (normal and two tangents) or one
  // one-sided limit (normal only): J v >= target, friction |f_t| <= mu f_n.
  struct Row {
    // A contact of one body with the ground acts on that body's twist (the
    // velocity of its centre of mass and its angular velocity): rate = point x twist.
    int body{-1};                    // >= 0: such a contact; -1: jacobian below
    Eigen::Matrix<double, 3, 6> point;
    Eigen::MatrixXd jacobian;        // 1 or 3 x all velocities
    double target{0.0};
    double friction{0.0};
    double rho{0.0};
    int key{-1};                     // identifies the contact across steps (warm start)
  };

  void Kinematics();
  // Jacobian (3 rows linear, then 3 angular) of a point on body `body` (world), over its path.
  Eigen::Matrix<double, 6, Eigen::Dynamic> PointJacobian(int body, const Eigen::Vector3d& point) const;
  // The velocity of a point on body `body` (world) from all velocities, by jacobian_.
  Eigen::Matrix<double, 3, Eigen::Dynamic> PointVelocityJacobian(int body, const Eigen::Vector3d& point) const;
  // The velocity of every body's centre of mass and its angular velocity,
  // and their accelerations at zero generalised acceleration (world).
  void BodyMotion(std::vector<Eigen::Vector3d>* velocity, std::vector<Eigen::Vector3d>* angular,
                  std::vector<Eigen::Vector3d>* acceleration, std::vector<Eigen::Vector3d>* angular_acceleration) const;
  void BuildRows(const std::vector<Eigen::Vector3d>& velocity, const std::vector<Eigen::Vector3d>& angular,
                 std::vector<Row>* rows) const;
  // A step's quadratic form, A = J^T W J + diag(diagonal) + springs^T springs:
  // J = jacobian_, W per body its mass and inertia on its twist, the springs
  // one row per actuator's restoring spring (scaled by the root of its coefficient).
  struct Quadratic {
    std::vector<Eigen::Matrix<double, 6, 6>> mass;
    Eigen::VectorXd diagonal;
    Eigen::MatrixXd springs;
  };
  // Solves A v = b + sum_rows J^T f for v, f the rows' Signorini and Coulomb
  // impulses (the multipliers, warm-started from the last step's).
  void SolveRows(const Quadratic& a, const Eigen::VectorXd& b, std::vector<Row>* rows, Eigen::VectorXd* v);
  double ActuatorLengthAndJacobian(int i, Eigen::RowVectorXd* jacobian) const;

  const RobotModel& model_;
  RigidTreeOptions options_;
  std::vector<Link> links_;                 // parents before children
  std::vector<int> link_of_body_;
  std::vector<Sphere> spheres_;
  std::vector<double> sphere_radius_;       // per body
  std::vector<Eigen::Vector3d> inertia_;    // per body: principal moments in its frame
  std::vector<std::pair<int, int>> touching_pairs_;  // bodies that may collide (not joined)
  std::vector<std::vector<int>> joint_dofs_;  // per joint: indices into its link's dofs, in joint order
  std::vector<int> joint_link_;
  std::vector<Eigen::Vector3d> marker_local_;
  std::vector<Eigen::Vector3d> actuator_a_local_, actuator_b_local_;
  int roots_{0};
  std::vector<double> group_mass_;            // per group of joined bodies (per root)
  std::vector<std::vector<int>> group_path_;  // per group: its velocity indices, root's first

  // State.
  double time_s_{0.0};
  std::vector<Eigen::Isometry3d> root_pose_;  // per group: its centre of mass, its root's orientation
  Eigen::VectorXd coordinates_;               // joint coordinates
  Eigen::VectorXd velocity_;                  // roots' (COM linear, angular, world), then joints'
  std::vector<bool> valve_on_;
  std::vector<double> valve_switch_s_;
  std::vector<double> pressure_;
  std::vector<std::pair<int, Eigen::Vector3d>> multipliers_;  // (key, (normal, t1, t2)) of the last step, by key
  RigidTreeTotals totals_;

  // Derived by Kinematics().
  std::vector<Eigen::Isometry3d> pose_;       // per body: its centre of mass frame in the world
  Eigen::MatrixXd jacobian_;  // every body's twist (centre of mass velocity, angular velocity) from velocity_, stacked
  std::vector<std::vector<Eigen::Vector3d>> dof_axis_, dof_origin_;  // per link, per dof (world)
  std::vector<std::vector<Eigen::Vector3d>> dof_mean_;  // per link, per dof: its group's mean linear velocity
};

}  // namespace softlab
