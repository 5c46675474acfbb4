// MuJoCo (Debian's libmujoco-dev 2.2.2) as a peer of softlab's two engines
// for lumped robots: the bundled pneumatic robot built in MuJoCo from the
// same RobotModel and run beside softlab-rigid and Bullet (with softlab's
// sequential impulses, and with Bullet's direct btMLCPSolver by Dantzig's and
// Lemke's pivoting). For each step dt
// (0.25 to 5 ms; Bullet to 2 ms) it prints the drift of the robot held under
// steady actuation, the travel of the rear-to-front wave gait and of its
// mirror as EvaluateGait scores them, and the cost of a step; then each
// simulator's wave travel relative to its own 0.25 ms value, and the step each
// needs to stay within 3% of it.
// The MuJoCo model (RobotMjcf) is a tree in reduced coordinates like
// softlab-rigid's (sim/src/rigid_tree.h), with MuJoCo's soft contacts and
// limits at the stiffest time constant MuJoCo accepts (2 dt).
// Run: build/bench/lumped_peer

#include <mujoco/mujoco.h>
#include <unistd.h>

#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "softlab/core/error.h"
#include "softlab/core/io.h"
#include "softlab/sim/gait.h"
#include "softlab/sim/gait_run.h"
#include "softlab/sim/robot.h"
#include "softlab/sim/robot_world.h"

namespace {

using namespace softlab;

double Now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

// ---------------------------------------------------------------------------
// The MJCF of a robot.

// A number as MJCF text: the shortest %g form that reads back to the same double.
std::string Num(double value) {
  char text[40];
  std::snprintf(text, sizeof text, "%.15g", value);
  if (std::strtod(text, nullptr) != value) std::snprintf(text, sizeof text, "%.17g", value);
  return text;
}

std::string Vec(const Eigen::Vector3d& v) { return Num(v.x()) + " " + Num(v.y()) + " " + Num(v.z()); }

// A name as an XML attribute value.
std::string Escape(const std::string& name) {
  std::string out;
  for (char c : name) {
    if (c == '&') out += "&amp;";
    else if (c == '<') out += "&lt;";
    else if (c == '>') out += "&gt;";
    else if (c == '"') out += "&quot;";
    else out += c;
  }
  return out;
}

// The kinematic tree of a robot: each body's parent and the joint that
// connects them. Each group of joined bodies is rooted at its first body
// (body 0 for a connected robot) and hangs from the world by a free joint.
struct Tree {
  std::vector<int> parent;    // #bodies; -1 for a root
  std::vector<int> joint;     // #bodies; the joint to the parent, -1 for a root
  std::vector<bool> reversed; // #bodies; the joint runs from its body_b (the parent) to its body_a
};

Tree BuildTree(const RobotModel& model) {
  const int n = static_cast<int>(model.bodies.size());
  Tree tree{std::vector<int>(n, -1), std::vector<int>(n, -1), std::vector<bool>(n, false)};
  std::vector<bool> placed(n, false), used(model.joints.size(), false);
  for (int root = 0; root < n; ++root) {
    if (placed[root]) continue;
    // Breadth first from the root: each joint is crossed once, from the body
    // already placed to the other.
    std::vector<int> queue{root};
    placed[root] = true;
    for (size_t q = 0; q < queue.size(); ++q) {
      const int body = queue[q];
      for (size_t j = 0; j < model.joints.size(); ++j) {
        const RobotJoint& joint = model.joints[j];
        if (used[j] || (joint.body_a != body && joint.body_b != body)) continue;
        used[j] = true;
        const int other = joint.body_a == body ? joint.body_b : joint.body_a;
        if (placed[other]) {
          throw InputError("lumped_peer: joint '" + joint.name + "' of robot '" + model.name +
                           "' closes a loop, which a MuJoCo tree cannot hold");
        }
        placed[other] = true;
        tree.parent[other] = body;
        tree.joint[other] = static_cast<int>(j);
        tree.reversed[other] = joint.body_a == other;
        queue.push_back(other);
      }
    }
  }
  return tree;
}

// Writes body i and its subtree.
void WriteBody(const RobotModel& model, const Tree& tree, int i, int depth, std::ostringstream& x) {
  const RobotBody& body = model.bodies[i];
  const std::string pad(2 * depth, ' ');
  // Body frames are parallel to the world at rest, so a child's position is
  // its offset from the parent's centre.
  const int parent = tree.parent[i];
  const Eigen::Vector3d pos =
      parent < 0 ? body.center_m : Eigen::Vector3d(body.center_m - model.bodies[parent].center_m);
  x << pad << "<body name=\"" << Escape(body.name) << "\" pos=\"" << Vec(pos) << "\">\n";
  if (parent < 0) x << pad << "  <freejoint name=\"" << Escape(body.name) << ".free\"/>\n";
  if (tree.joint[i] >= 0) {
    const RobotJoint& joint = model.joints[tree.joint[i]];
    const JointSpring& k = joint.spring;
    const Eigen::Vector3d at = joint.anchor_m - body.center_m;
    // The joint frame: x the axis, z up, y = z x x. softlab's joint
    // coordinates are a slide along x, then rotations about x (twist), y and
    // z, each about the frame the previous ones left; MuJoCo composes a
    // body's joints in the same way, in the order they are listed. When the
    // tree runs from body_b to body_a the motion is inverted: the same
    // coordinates in reverse order, about negated axes, so that every MuJoCo
    // coordinate equals softlab's and the slide keeps its range.
    const double sign = tree.reversed[i] ? -1.0 : 1.0;
    const Eigen::Vector3d ax = sign * joint.axis, az = sign * joint.up, ay = sign * joint.up.cross(joint.axis);
    auto slide = [&] {
      if (joint.type != JointType::kPrismaticSpherical) return;
      x << pad << "  <joint name=\"" << Escape(joint.name) << ".slide\" type=\"slide\" pos=\"" << Vec(at)
        << "\" axis=\"" << Vec(ax) << "\" stiffness=\"" << Num(k.linear_n_m) << "\" damping=\""
        << Num(k.linear_damping_n_s_m) << "\" limited=\"true\" range=\"" << Num(joint.min_extension_m) << " "
        << Num(joint.max_extension_m) << "\"/>\n";
    };
    auto hinge = [&](const char* what, const Eigen::Vector3d& axis, double stiffness, double damping) {
      x << pad << "  <joint name=\"" << Escape(joint.name) << "." << what << "\" type=\"hinge\" pos=\"" << Vec(at)
        << "\" axis=\"" << Vec(axis) << "\" stiffness=\"" << Num(stiffness) << "\" damping=\"" << Num(damping)
        << "\"/>\n";
    };
    const bool twists = joint.type != JointType::kFixed;
    const bool bends = joint.type == JointType::kSpherical || joint.type == JointType::kPrismaticSpherical;
    if (!tree.reversed[i]) {
      slide();
      if (twists) hinge("twist", ax, k.twist_n_m_rad, k.twist_damping_n_m_s_rad);
      if (bends) hinge("bend_y", ay, k.bend_n_m_rad[0], k.bend_damping_n_m_s_rad[0]);
      if (bends) hinge("bend_z", az, k.bend_n_m_rad[1], k.bend_damping_n_m_s_rad[1]);
    } else {
      if (bends) hinge("bend_z", az, k.bend_n_m_rad[1], k.bend_damping_n_m_s_rad[1]);
      if (bends) hinge("bend_y", ay, k.bend_n_m_rad[0], k.bend_damping_n_m_s_rad[0]);
      if (twists) hinge("twist", ax, k.twist_n_m_rad, k.twist_damping_n_m_s_rad);
      slide();
    }
  }
  // A solid box: its centre of mass at the body frame's origin.
  const Eigen::Vector3d s = body.size_m;
  x << pad << "  <inertial pos=\"0 0 0\" mass=\"" << Num(body.mass_kg) << "\" diaginertia=\"" << Vec(BoxInertia(body))
    << "\"/>\n";
  x << pad << "  <geom class=\"look\" size=\"" << Vec(s / 2) << "\"/>\n";
  // Contact through 8 spheres inside the box's corners, as both engines.
  const CornerSpheres corners = BodyCornerSpheres(body);
  for (const Eigen::Vector3d& center : corners.centers_m) {
    x << pad << "  <geom class=\"corner\" size=\"" << Num(corners.radius_m) << "\" pos=\"" << Vec(center) << "\"/>\n";
  }
  // The actuators' attachment points.
  auto site = [&](const std::string& name, const Eigen::Vector3d& point) {
    x << pad << "  <site name=\"" << Escape(name) << "\" pos=\"" << Vec(point - body.center_m) << "\"/>\n";
  };
  for (const RobotActuator& a : model.actuators) {
    if (a.body_a == i) site(a.name + ".a", a.point_a_m);
    if (a.body_b == i) site(a.name + ".b", a.point_b_m);
  }
  for (size_t c = 0; c < model.bodies.size(); ++c) {
    if (tree.parent[c] == i) WriteBody(model, tree, static_cast<int>(c), depth + 1, x);
  }
  x << pad << "</body>\n";
}

/// The MJCF of `model` stepped at `dt_s`: bodies as solid boxes touching
/// through corner spheres, each group of joined bodies a tree on a free
/// joint, joint springs and dampers on the joint coordinates, travel limits,
/// and per actuator a spatial tendon between its points, limited to
/// [min_length_m, max_length_m], carrying two actuators: "<name>.push", whose
/// ctrl is the pressure fraction (force = force_n x ctrl), and
/// "<name>.spring", ctrl 1 while the valve is off (force = spring_n_m
/// (min_length_m - L) - damping_n_s_m dL/dt) and 0 while on. Contacts and
/// limits have MuJoCo's time constant 2 dt (the stiffest it accepts) and a
/// stiff impedance (0.99-0.999). Throws InputError for what it cannot map: a
/// loop of joints, compliant ground contact, restitution.
std::string RobotMjcf(const RobotModel& model, double dt_s) {
  if (model.ground.contact_stiffness_n_m > 0 || model.ground.restitution > 0) {
    throw InputError("lumped_peer: robot '" + model.name + "' has compliant (" +
                     FormatNumber(model.ground.contact_stiffness_n_m) + " N/m) or bouncing (restitution " +
                     FormatNumber(model.ground.restitution) + ") ground contact, which the MuJoCo model does not map");
  }
  const Tree tree = BuildTree(model);
  const std::string solref = Num(2 * dt_s) + " 1", solimp = "0.99 0.999 0.001";
  const size_t contacts = 64 * model.bodies.size();  // generous: the health check reports an overflow
  std::ostringstream x;
  x << "<mujoco model=\"" << Escape(model.name) << "\">\n";
  x << "  <compiler angle=\"radian\" inertiafromgeom=\"false\"/>\n";
  x << "  <option timestep=\"" << Num(dt_s) << "\" gravity=\"0 0 " << Num(-model.gravity_m_s2)
    << "\" integrator=\"Euler\" solver=\"Newton\" cone=\"pyramidal\" iterations=\"100\" tolerance=\"1e-8\"/>\n";
  x << "  <size nconmax=\"" << contacts << "\" njmax=\"" << 5 * contacts << "\"/>\n";
  x << "  <default>\n";
  x << "    <geom condim=\"" << (model.ground.friction > 0 ? 3 : 1) << "\" friction=\"" << Num(model.ground.friction)
    << " 0 0\" solref=\"" << solref << "\" solimp=\"" << solimp << "\"/>\n";
  x << "    <joint solreflimit=\"" << solref << "\" solimplimit=\"" << solimp << "\"/>\n";
  x << "    <tendon solreflimit=\"" << solref << "\" solimplimit=\"" << solimp << "\"/>\n";
  x << "    <default class=\"look\"><geom type=\"box\" contype=\"0\" conaffinity=\"0\" group=\"1\"/></default>\n";
  x << "    <default class=\"corner\"><geom type=\"sphere\"/></default>\n";
  x << "  </default>\n";
  x << "  <worldbody>\n";
  x << "    <geom name=\"ground\" type=\"plane\" size=\"0 0 1\"/>\n";
  for (size_t i = 0; i < model.bodies.size(); ++i) {
    if (tree.parent[i] < 0) WriteBody(model, tree, static_cast<int>(i), 2, x);
  }
  x << "  </worldbody>\n";
  if (!model.actuators.empty()) {
    x << "  <tendon>\n";
    for (const RobotActuator& a : model.actuators) {
      x << "    <spatial name=\"" << Escape(a.name) << "\" limited=\"true\" range=\"" << Num(a.min_length_m) << " "
        << Num(a.max_length_m) << "\"><site site=\"" << Escape(a.name) << ".a\"/><site site=\"" << Escape(a.name)
        << ".b\"/></spatial>\n";
    }
    x << "  </tendon>\n";
    x << "  <actuator>\n";
    for (const RobotActuator& a : model.actuators) {
      x << "    <general name=\"" << Escape(a.name) << ".push\" tendon=\"" << Escape(a.name) << "\" gainprm=\""
        << Num(a.force_n) << "\" ctrllimited=\"true\" ctrlrange=\"0 1\"/>\n";
      // Affine gain: force = ctrl (k min_length - k L - c dL/dt).
      x << "    <general name=\"" << Escape(a.name) << ".spring\" tendon=\"" << Escape(a.name)
        << "\" gaintype=\"affine\" gainprm=\"" << Num(a.spring_n_m * a.min_length_m) << " " << Num(-a.spring_n_m)
        << " " << Num(-a.damping_n_s_m) << "\" ctrllimited=\"true\" ctrlrange=\"0 1\"/>\n";
    }
    x << "  </actuator>\n";
  }
  x << "</mujoco>\n";
  return x.str();
}

// ---------------------------------------------------------------------------
// The MuJoCo world of one robot, with RobotWorld's interface.

class MujocoRobot {
 public:
  // Loads RobotMjcf(model, dt_s) through a temporary file (mj_loadXML reads
  // files); throws SimulationError with MuJoCo's message if it fails.
  MujocoRobot(const RobotModel& model, double dt_s) : model_(model), dt_s_(dt_s) {
    char path[] = "/tmp/softlab_lumped_peer_XXXXXX.xml";
    const int fd = mkstemps(path, 4);
    if (fd < 0) throw SimulationError("lumped_peer: cannot create a temporary file for the MuJoCo model");
    close(fd);
    std::ofstream(path) << RobotMjcf(model, dt_s);
    char error[1000] = "";
    mj_ = mj_loadXML(path, nullptr, error, sizeof error);
    std::remove(path);
    if (!mj_) {
      throw SimulationError("lumped_peer: MuJoCo " + std::string(mj_versionString()) + " could not load the model of "
                            "robot '" + model.name + "' at dt " + FormatNumber(dt_s) + " s: " + error);
    }
    data_ = mj_makeData(mj_);
    for (const RobotActuator& a : model.actuators) {
      push_.push_back(mj_name2id(mj_, mjOBJ_ACTUATOR, (a.name + ".push").c_str()));
      spring_.push_back(mj_name2id(mj_, mjOBJ_ACTUATOR, (a.name + ".spring").c_str()));
      data_->ctrl[spring_.back()] = 1;  // valves start off
    }
    valve_on_.assign(model.actuators.size(), false);
    pressure_.assign(model.actuators.size(), 0.0);
    mj_kinematics(mj_, data_);
  }
  ~MujocoRobot() {
    mj_deleteData(data_);
    mj_deleteModel(mj_);
  }
  MujocoRobot(const MujocoRobot&) = delete;
  MujocoRobot& operator=(const MujocoRobot&) = delete;

  /// The valve of actuator i for the following steps. MuJoCo cannot switch
  /// within a step: a switch due within the next step (`switch_after_s`)
  /// happens at the nearer of its boundaries.
  void SetActuator(int i, bool on, double switch_after_s = std::numeric_limits<double>::infinity()) {
    valve_on_[i] = on != (switch_after_s < dt_s_ / 2);
  }

  void Step() {
    // The pressure follows the valve through its first-order lag, exactly
    // over the step; the push acts with the step's mean pressure (as
    // softlab-rigid; Bullet holds the pressure at the step's end), and the
    // restoring spring acts while the valve is off.
    for (size_t i = 0; i < valve_on_.size(); ++i) {
      const double tau = model_.actuators[i].rise_time_s;
      const double target = valve_on_[i] ? 1.0 : 0.0;
      double mean = target;
      if (tau > 0) {
        const double decay = std::exp(-dt_s_ / tau);
        mean = target + (pressure_[i] - target) * tau * (1 - decay) / dt_s_;
        pressure_[i] = target + (pressure_[i] - target) * decay;
      } else {
        pressure_[i] = target;
      }
      data_->ctrl[push_[i]] = mean;
      data_->ctrl[spring_[i]] = valve_on_[i] ? 0.0 : 1.0;
    }
    mj_step(mj_, data_);
    // mj_step leaves the positions of the step's start in xipos: update them.
    mj_kinematics(mj_, data_);
    ++steps_;
  }

  double time_s() const { return steps_ * dt_s_; }

  /// Mass-weighted centre of all bodies (m).
  Eigen::Vector3d CenterOfMass() const {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    double mass = 0;
    for (int b = 1; b < mj_->nbody; ++b) {
      sum += mj_->body_mass[b] * Eigen::Vector3d(data_->xipos[3 * b], data_->xipos[3 * b + 1], data_->xipos[3 * b + 2]);
      mass += mj_->body_mass[b];
    }
    return sum / mass;
  }

  /// "" while the state is sound, else why the run blew up: MuJoCo found a
  /// bad number (and reset the state), ran out of contacts or constraint
  /// rows, or a body moves faster than max_speed_m_s. The joints hold by
  /// construction, so there is no joint error to check.
  std::string CheckHealth(double max_speed_m_s, double /*max_joint_error_m*/ = 0) const {
    const std::string when = " at t = " + FormatNumber(time_s()) + " s";
    for (int w : {mjWARN_BADQPOS, mjWARN_BADQVEL, mjWARN_BADQACC}) {
      if (data_->warning[w].number > 0) return "MuJoCo found a bad number in its state and reset it" + when;
    }
    if (data_->warning[mjWARN_CONTACTFULL].number > 0 || data_->warning[mjWARN_CNSTRFULL].number > 0) {
      return "MuJoCo ran out of contacts or constraint rows" + when;
    }
    mj_comPos(mj_, data_);
    mj_comVel(mj_, data_);
    for (int b = 1; b < mj_->nbody; ++b) {
      mjtNum v[6];  // angular, then linear, of the body frame's origin (its centre of mass)
      mj_objectVelocity(mj_, data_, mjOBJ_BODY, b, v, 0);
      const double speed = std::sqrt(v[3] * v[3] + v[4] * v[4] + v[5] * v[5]);
      const std::string body = mj_id2name(mj_, mjOBJ_BODY, b);
      if (!std::isfinite(speed)) return "body '" + body + "' has a non-finite state" + when;
      if (speed > max_speed_m_s) {
        return "body '" + body + "' moves at " + FormatNumber(speed) + " m/s" + when + " (limit " +
               FormatNumber(max_speed_m_s) + " m/s)";
      }
    }
    return "";
  }

 private:
  const RobotModel& model_;
  double dt_s_;
  long steps_{0};
  mjModel* mj_{nullptr};
  mjData* data_{nullptr};
  std::vector<int> push_, spring_;  // #actuators: MuJoCo actuator ids
  std::vector<bool> valve_on_;
  std::vector<double> pressure_;    // #actuators: fraction of full force at the current time
};

// ---------------------------------------------------------------------------
// The measurements.

// Bullet with softlab's sequential impulses (its engine), and with Bullet's
// direct mixed-LCP solver (btMLCPSolver) by Dantzig's and Lemke's pivoting.
enum class Simulator { kSoftlabRigid, kBullet, kBulletDantzig, kBulletLemke, kMujoco };
const Simulator kSimulators[] = {Simulator::kSoftlabRigid, Simulator::kBullet, Simulator::kBulletDantzig,
                                 Simulator::kBulletLemke, Simulator::kMujoco};
constexpr int kSimulatorCount = static_cast<int>(std::size(kSimulators));

const char* SimulatorName(Simulator s) {
  switch (s) {
    case Simulator::kSoftlabRigid: return "softlab-rigid";
    case Simulator::kBullet: return "bullet";
    case Simulator::kBulletDantzig: return "bullet-dantzig";
    case Simulator::kBulletLemke: return "bullet-lemke";
    case Simulator::kMujoco: return "mujoco";
  }
  return "";
}

bool IsBullet(Simulator s) {
  return s == Simulator::kBullet || s == Simulator::kBulletDantzig || s == Simulator::kBulletLemke;
}

// The wave of one actuator at a time over equal shares of the period:
// rear to front (actuator i on in [i / n, (i + 1) / n)) or its mirror.
Gait Wave(int actuators, double period_s, bool rear_to_front) {
  Gait gait{period_s, {}, {}};
  for (int i = 0; i < actuators; ++i) {
    const double on = static_cast<double>(rear_to_front ? i : actuators - 1 - i) / actuators;
    gait.on_fraction.push_back(on);
    gait.off_fraction.push_back(std::fmod(on + 1.0 / actuators, 1.0));
  }
  return gait;
}

struct Drift {
  double drift_m{0.0};
  long steps{0};
  double seconds{0.0};  // wall time
  std::string failure;  // "" unless it blew up
};

// Held actuation: all chambers on from t = 0.2 s, 3 s in all; the horizontal
// drift of the centre of mass over the last 2 s. `check(world)` is the
// world's health check.
template <typename World, typename Check>
Drift HeldDrift(const RobotModel& model, World& world, double dt_s, Check check) {
  Drift out;
  const long steps = std::lround(3.0 / dt_s), mark = std::lround(1.0 / dt_s);
  Eigen::Vector3d start = world.CenterOfMass();
  const double t0 = Now();
  for (long s = 0; s < steps; ++s) {
    for (size_t a = 0; a < model.actuators.size(); ++a) world.SetActuator(static_cast<int>(a), s * dt_s >= 0.2 - 1e-12);
    if (s == mark) start = world.CenterOfMass();
    world.Step();
    out.steps = s + 1;
    if ((s + 1) % 10 == 0) {
      out.failure = check(world);
      if (!out.failure.empty()) break;
    }
  }
  out.seconds = Now() - t0;
  const Eigen::Vector3d moved = world.CenterOfMass() - start;
  out.drift_m = moved.head<2>().norm();
  return out;
}

// EvaluateGait's run on MuJoCo (RunGaitIn, sim/gait_run.h): the same settle,
// warm-up and scored periods, blow-up checks every 10 steps, and the centre
// of mass interpolated at the exact start and end of the scored periods. The
// valves switch at step boundaries, not at the gait's exact times as on
// softlab-rigid: each at the boundary nearest its switch (the switches of
// the waves here fall on boundaries, up to roundoff), while the pressure
// follows the valve through the exact lag (MujocoRobot::Step).
GaitResult MujocoGait(const RobotModel& model, const Gait& gait, const GaitOptions& options) {
  CheckGait(model, gait);
  MujocoRobot world(model, options.dt_s);
  return RunGaitIn(&world, model, gait, options, [](const MujocoRobot&) {});
}

// One row of the table: one simulator at one step.
struct Row {
  bool run{false};
  double drift_mm{NAN};
  double wave_mm{NAN};    // per period
  double mirror_mm{NAN};  // per period
  double us_per_step{NAN};
  std::string failure;
};

Row Measure(const RobotModel& model, Simulator simulator, double dt_s) {
  const int n = static_cast<int>(model.actuators.size());
  const Gait wave = Wave(n, 1.2, true), mirror = Wave(n, 1.2, false);
  GaitOptions options;
  options.dt_s = dt_s;
  Row row;
  row.run = true;
  Drift drift;
  GaitResult results[2];
  double seconds = 0;
  if (simulator == Simulator::kMujoco) {
    MujocoRobot world(model, dt_s);
    drift = HeldDrift(model, world, dt_s, [&](const MujocoRobot& w) { return w.CheckHealth(options.max_speed_m_s); });
    const double t1 = Now();
    results[0] = MujocoGait(model, wave, options);
    results[1] = MujocoGait(model, mirror, options);
    seconds = drift.seconds + (Now() - t1);
  } else {
    RobotWorldSettings settings{dt_s, options.solver_iterations, IsBullet(simulator) ? RobotEngine::kBullet
                                                                                     : RobotEngine::kSoftlabRigid};
    if (simulator == Simulator::kBulletDantzig) settings.bullet_solver = BulletSolver::kDantzig;
    if (simulator == Simulator::kBulletLemke) settings.bullet_solver = BulletSolver::kLemke;
    RobotWorld world(model, settings);
    drift = HeldDrift(model, world, dt_s, [&](const RobotWorld& w) {
      return w.CheckHealth(options.max_speed_m_s, options.max_joint_error_m);
    });
    // EvaluateGait's run (RunGaitIn), in a world with these settings.
    const double t1 = Now();
    for (int g = 0; g < 2; ++g) {
      RobotWorld fresh(model, settings);
      results[g] = RunGaitIn(&fresh, model, g == 0 ? wave : mirror, options, [](const RobotWorld&) {});
    }
    seconds = drift.seconds + (Now() - t1);
  }
  row.us_per_step = seconds / (drift.steps + results[0].steps + results[1].steps) * 1e6;
  if (drift.failure.empty()) row.drift_mm = drift.drift_m * 1e3;
  else row.failure += "held: " + drift.failure + "; ";
  for (int g = 0; g < 2; ++g) {
    if (results[g].failed) {
      row.failure += std::string(g == 0 ? "wave" : "mirror") + ": " + results[g].failure + "; ";
    } else {
      (g == 0 ? row.wave_mm : row.mirror_mm) = results[g].distance_per_period_m * 1e3;
    }
  }
  return row;
}

std::string Cell(double value, const char* format, int width) {
  char text[40];
  if (std::isnan(value)) std::snprintf(text, sizeof text, "%*s", width, "failed");
  else std::snprintf(text, sizeof text, format, width, value);
  return text;
}

}  // namespace

int main() {
  mju_user_warning = [](const char* message) { std::fprintf(stderr, "MuJoCo warning: %s\n", message); };
  const RobotModel model = ReadRobotFile(SOFTLAB_SOURCE_DIR "/data/robots/pneumatic.json");
  const std::vector<double> steps = {0.25e-3, 0.5e-3, 1e-3, 2e-3, 4e-3, 5e-3};
  std::printf("robot '%s' (%zu bodies, %zu joints, %zu actuators) on softlab-rigid, Bullet and MuJoCo %s\n",
              model.name.c_str(), model.bodies.size(), model.joints.size(), model.actuators.size(),
              mj_versionString());
  std::printf("held: all chambers on from 0.2 s, horizontal drift of the centre of mass over t = 1-3 s\n");
  std::printf("wave / mirror: +x travel per period of the rear-to-front wave (period 1.2 s) and its mirror, "
              "scored as EvaluateGait\n");
  std::printf("us/step: wall time of the three runs over their steps (noisy: the machine is shared)\n\n");
  std::printf("dt_ms  simulator        held_drift_mm  wave_mm_per_period  mirror_mm_per_period  us_per_step\n");
  std::fflush(stdout);
  std::vector<std::vector<Row>> rows(steps.size(), std::vector<Row>(kSimulatorCount));
  for (size_t d = 0; d < steps.size(); ++d) {
    for (int s = 0; s < kSimulatorCount; ++s) {
      const Simulator simulator = kSimulators[s];
      // Bullet creeps under steady actuation from 1 ms on and is documented
      // as unusable above 2 ms (docs/robots.md, "The step size").
      if (IsBullet(simulator) && steps[d] > 2.1e-3) continue;
      const Row row = Measure(model, simulator, steps[d]);
      rows[d][s] = row;
      std::printf("%5.2f  %-15s  %13s  %18s  %20s  %11.1f%s%s\n", steps[d] * 1e3, SimulatorName(simulator),
                  Cell(row.drift_mm, "%*.4f", 13).c_str(), Cell(row.wave_mm, "%*.3f", 18).c_str(),
                  Cell(row.mirror_mm, "%*.3f", 20).c_str(), row.us_per_step, row.failure.empty() ? "" : "  ",
                  row.failure.c_str());
      std::fflush(stdout);
    }
  }

  // Each simulator against itself: the wave's travel at each step relative
  // to its travel at the smallest.
  std::printf("\nconverged-travel error: the wave's travel relative to the simulator's own at %.2f ms\n",
              steps[0] * 1e3);
  std::printf("simulator      ");
  for (double dt : steps) std::printf("  %6.2f ms", dt * 1e3);
  std::printf("\n");
  std::string needs;
  for (int s = 0; s < kSimulatorCount; ++s) {
    std::printf("%-15s", SimulatorName(kSimulators[s]));
    const double reference = rows[0][s].wave_mm;
    // The largest step up to which every step stays within 3%.
    double within = 0;
    bool still = true;
    for (size_t d = 0; d < steps.size(); ++d) {
      const Row& row = rows[d][s];
      const double error = (row.wave_mm - reference) / std::abs(reference);
      if (!row.run) std::printf("  %9s", "-");
      else if (std::isnan(error)) std::printf("  %9s", "failed");
      else std::printf("  %+8.1f%%", 100 * error);
      still = still && row.run && std::abs(error) <= 0.03;
      if (still) within = steps[d];
    }
    std::printf("\n");
    char text[120];
    if (within > 0) std::snprintf(text, sizeof text, "%s%s dt <= %.2f ms", needs.empty() ? "" : ", ",
                                  SimulatorName(kSimulators[s]), within * 1e3);
    else std::snprintf(text, sizeof text, "%s%s none", needs.empty() ? "" : ", ", SimulatorName(kSimulators[s]));
    needs += text;
  }
  std::printf("within 3%% of its own %.2f ms travel at every step up to: %s\n", steps[0] * 1e3, needs.c_str());
  std::fflush(stdout);
  return 0;
}
