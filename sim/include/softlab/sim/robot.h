#pragma once
// The lumped-parameter robot of the paper's Section 2: rigid bodies joined by
// visco-elastic joints and driven by on/off pneumatic actuators. A RobotModel
// is immutable data (read from a "softlab.robot/1" JSON file, schema in
// docs/robots.md); every simulation builds its own world from it, so many
// worlds run at once from one model. SI units throughout; world frame z up,
// forward is +x, the ground is the plane z = 0.

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

namespace softlab {

class JsonField;  // softlab/core/json.h

/// The bulk material the joints' stiffness and the bodies' masses come from.
struct RobotMaterial {
  std::string name;
  double density_kg_m3{1070.0};
  double youngs_modulus_pa{1.5e5};
  double poisson_ratio{0.45};
  double damping_s{0.005};  // stiffness-proportional (Kelvin-Voigt) time: c = damping_s * k
};

/// The "material" block of a robot file: name (optional), density_kg_m3,
/// youngs_modulus_pa, poisson_ratio in (-1, 0.5), damping_s (optional, >= 0;
/// absent: `default_damping_s`). InputError naming the field otherwise.
RobotMaterial ParseRobotMaterial(const JsonField& field, double default_damping_s);

struct RobotBody {
  std::string name;
  Eigen::Vector3d size_m{0.01, 0.01, 0.01};  // box edge lengths along world x, y, z at rest
  Eigen::Vector3d center_m{0, 0, 0};         // centre of mass at rest, world
  double mass_kg{0.0};
  bool mass_from_density{true};              // false: mass_kg was given explicitly
};

/// The principal moments of inertia of a body, a solid box, about its
/// centre of mass along x, y and z (kg m^2): m (b^2 + c^2) / 12 and so on.
Eigen::Vector3d BoxInertia(const RobotBody& body);

/// How a body touches the world in both engines: spheres inside its box's
/// eight corners, each touching the box's three faces there (radius 2 mm, or
/// a quarter of the box's smallest side).
struct CornerSpheres {
  double radius_m{0.0};
  std::array<Eigen::Vector3d, 8> centers_m;  // in the body's frame (axis-aligned at rest, origin at its centre)
};
CornerSpheres BodyCornerSpheres(const RobotBody& body);

enum class JointType {
  kFixed,               // all six relative motions locked
  kHinge,               // rotation about the axis only
  kSpherical,           // rotations free (springs), translations locked
  kPrismaticSpherical,  // the paper's deformable segment: spherical plus sliding along the axis
};

/// "fixed", "hinge", "spherical", "prismatic_spherical".
const char* JointTypeName(JointType type);

/// Visco-elastic forcing of one joint, in the joint frame (x = axis).
struct JointSpring {
  double linear_n_m{0.0};          // along the axis (prismatic joints only)
  double linear_damping_n_s_m{0.0};
  Eigen::Vector2d bend_n_m_rad{0, 0};          // about joint y and z
  Eigen::Vector2d bend_damping_n_m_s_rad{0, 0};
  double twist_n_m_rad{0.0};                   // about the axis
  double twist_damping_n_m_s_rad{0.0};
};

/// The cross-section a joint's springs are derived from: a bar of this
/// length (along the axis), width (joint y) and height (joint z).
struct JointSection {
  bool present{false};
  double length_m{0.0};
  double width_m{0.0};
  double height_m{0.0};
};

struct RobotJoint {
  std::string name;
  JointType type{JointType::kSpherical};
  int body_a{-1};                      // index into bodies
  int body_b{-1};
  Eigen::Vector3d anchor_m{0, 0, 0};   // world, at rest
  Eigen::Vector3d axis{1, 0, 0};       // world unit vector at rest
  Eigen::Vector3d up{0, 0, 1};         // world unit vector at rest, perpendicular to axis (joint z)
  double min_extension_m{0.0};         // prismatic travel limits (<= 0 <= max)
  double max_extension_m{0.0};
  JointSection section;                // when present, spring is derived from the material
  JointSpring spring;                  // the forcing in use (derived or given)
};

/// A pneumatic actuator between two points: on, it pushes them apart with a
/// constant force until max_length_m; off, a spring pulls it back to
/// min_length_m. Both lengths are hard limits. The force follows the valve
/// with a first-order lag of rise_time_s (the chamber filling and venting
/// through its tube); 0 switches it instantly.
struct RobotActuator {
  std::string name;
  int body_a{-1};
  int body_b{-1};
  Eigen::Vector3d point_a_m{0, 0, 0};  // world, at rest
  Eigen::Vector3d point_b_m{0, 0, 0};
  double force_n{1.0};
  double rise_time_s{0.0};
  double min_length_m{0.0};
  double max_length_m{0.0};
  double spring_n_m{0.0};              // restoring spring when off
  double damping_n_s_m{0.0};
};

struct RobotMarker {
  std::string name;
  int body{-1};
  Eigen::Vector3d position_m{0, 0, 0};  // world, at rest
};

struct RobotGround {
  double friction{0.8};     // Coulomb coefficient between a body and the ground
  double restitution{0.0};
  // Compliant contact, per contact point (Bullet solves it as an implicit
  // spring-damper): silicone on a table is soft, and a rigid contact makes
  // the rocking of box bodies depend on the step size. 0 = rigid contact.
  double contact_stiffness_n_m{0.0};
  double contact_damping_n_s_m{0.0};
};

struct RobotModel {
  std::string name;
  std::string description;
  std::string source_sha256;          // of the file it was read from ("" if built in code)
  double gravity_m_s2{9.81};
  RobotGround ground;
  RobotMaterial material;
  std::vector<RobotBody> bodies;
  std::vector<RobotJoint> joints;
  std::vector<RobotActuator> actuators;
  std::vector<RobotMarker> markers;

  double total_mass_kg() const;
  /// Index of the body called `name`, or -1.
  int FindBody(const std::string& name) const;
};

/// Reads a robot file. Throws InputError "path: <json pointer>: what" on a
/// JSON syntax error (with line and column), a missing or wrong field, an
/// unknown joint type or body name, a non-positive mass or size, or limits
/// that do not contain the rest state.
RobotModel ReadRobotFile(const std::string& path);

/// Parses robot JSON text; `origin` names it in errors.
RobotModel ParseRobotJson(const std::string& text, const std::string& origin);

/// The model with another material: masses of bodies without an explicit
/// mass and springs of joints with a section are recomputed.
RobotModel WithMaterial(const RobotModel& model, const RobotMaterial& material);

/// What a robot differs in from a model of it, as factors on the model's
/// values: what `softlab synthesize mocap` perturbs and `softlab identify`
/// fits. The lumped robot's actuators have a rise time; a soft robot's SMA
/// wires (soft_robot.h) have heating and cooling times instead.
struct RobotScales {
  double friction{1.0};    // ground friction
  double force{1.0};       // every actuator's force (a soft robot: every wire's pull)
  double stiffness{1.0};   // the material's Young's modulus (joint springs with a section follow)
  double damping{1.0};     // the material's damping time (joint dampers with a section follow)
  double rise_time{1.0};   // lumped: every actuator's rise time (the chambers' filling and venting lag)
  double heating{1.0};     // soft: every wire's heating time constant
  double cooling{1.0};     // soft: every wire's cooling time constant
};

/// InputError naming `robot` unless every scale is positive and finite.
void CheckRobotScales(const std::string& robot, const RobotScales& scales);

/// The model with its values scaled; InputError unless every scale is
/// positive and finite, and the heating and cooling scales (which a lumped
/// robot does not have) are 1.
RobotModel ScaledRobot(const RobotModel& model, const RobotScales& scales);

/// The springs of a bar section of `material`: axial E A / l, bending E I / l
/// about joint y and z, torsion G J / l (J of a rectangle, Roark), each
/// damping = damping_s times its stiffness.
JointSpring SectionSpring(const JointSection& section, const RobotMaterial& material);

/// Critical damping 2 sqrt(k m) of a spring k (N/m or N m/rad) on an
/// effective mass or inertia m (kg or kg m^2).
double CriticalDamping(double stiffness, double mass);

/// One line per joint degree of freedom with its stiffness, damping,
/// effective inertia, natural frequency and damping ratio, for the two joined
/// bodies as a free pair (the rest of the robot and the ground neglected):
/// the check a user makes of a robot file before trusting a gait.
struct JointModeEstimate {
  std::string joint;
  std::string dof;           // "axial", "bend_y", "bend_z", "twist"
  double stiffness{0.0};
  double damping{0.0};
  double effective_inertia{0.0};
  double natural_frequency_hz{0.0};
  double damping_ratio{0.0};
};
std::vector<JointModeEstimate> EstimateJointModes(const RobotModel& model);

}  // namespace softlab
