#include "softlab/sim/robot.h"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <set>

#include "softlab/core/error.h"
#include "softlab/core/io.h"
#include "softlab/core/json.h"
#include "softlab/core/sha256.h"

namespace softlab {
namespace {

Eigen::Vector3d Vector3(const JsonField& field) {
  const std::vector<double> v = field.Numbers(3);
  return Eigen::Vector3d(v[0], v[1], v[2]);
}

Eigen::Vector3d UnitVector(const JsonField& field) {
  const Eigen::Vector3d v = Vector3(field);
  if (!(v.norm() > 1e-12)) field.Fail("must be a non-zero direction");
  return v.normalized();
}

int BodyIndex(const RobotModel& model, const JsonField& field) {
  const std::string name = field.String();
  const int index = model.FindBody(name);
  if (index < 0) {
    std::string known;
    for (const RobotBody& body : model.bodies) known += (known.empty() ? "" : ", ") + body.name;
    field.Fail("no body called '" + name + "' (bodies: " + known + ")");
  }
  return index;
}

JointType ParseJointType(const JsonField& field) {
  const std::string name = field.String();
  for (JointType type : {JointType::kFixed, JointType::kHinge, JointType::kSpherical, JointType::kPrismaticSpherical}) {
    if (name == JointTypeName(type)) return type;
  }
  field.Fail("unknown joint type '" + name + "' (fixed, hinge, spherical, prismatic_spherical)");
}

JointSpring ParseSpring(const JsonField& field) {
  JointSpring spring;
  spring.linear_n_m = field.Has("linear_n_m") ? field["linear_n_m"].NonNegativeNumber() : 0.0;
  spring.linear_damping_n_s_m = field.Has("linear_damping_n_s_m") ? field["linear_damping_n_s_m"].NonNegativeNumber() : 0.0;
  if (field.Has("bend_n_m_rad")) {
    const std::vector<double> k = field["bend_n_m_rad"].Numbers(2);
    if (k[0] < 0 || k[1] < 0) field["bend_n_m_rad"].Fail("must not be negative");
    spring.bend_n_m_rad = {k[0], k[1]};
  }
  if (field.Has("bend_damping_n_m_s_rad")) {
    const std::vector<double> c = field["bend_damping_n_m_s_rad"].Numbers(2);
    if (c[0] < 0 || c[1] < 0) field["bend_damping_n_m_s_rad"].Fail("must not be negative");
    spring.bend_damping_n_m_s_rad = {c[0], c[1]};
  }
  spring.twist_n_m_rad = field.Has("twist_n_m_rad") ? field["twist_n_m_rad"].NonNegativeNumber() : 0.0;
  spring.twist_damping_n_m_s_rad =
      field.Has("twist_damping_n_m_s_rad") ? field["twist_damping_n_m_s_rad"].NonNegativeNumber() : 0.0;
  return spring;
}

JointSection ParseSection(const JsonField& field) {
  const std::vector<double> s = field.Numbers(3);
  if (!(s[0] > 0 && s[1] > 0 && s[2] > 0)) field.Fail("length, width and height must be positive");
  JointSection section;
  section.present = true;
  section.length_m = s[0];
  section.width_m = s[1];
  section.height_m = s[2];
  return section;
}

}  // namespace

RobotMaterial ParseRobotMaterial(const JsonField& field, double default_damping_s) {
  RobotMaterial material;
  material.name = field.StringOr("name", "");
  material.density_kg_m3 = field["density_kg_m3"].PositiveNumber();
  material.youngs_modulus_pa = field["youngs_modulus_pa"].PositiveNumber();
  material.poisson_ratio = field["poisson_ratio"].Number();
  if (!(material.poisson_ratio > -1 && material.poisson_ratio < 0.5)) field["poisson_ratio"].Fail("must be in (-1, 0.5)");
  material.damping_s = field.Has("damping_s") ? field["damping_s"].NonNegativeNumber() : default_damping_s;
  return material;
}

namespace {

void FillMass(const RobotMaterial& material, RobotBody* body) {
  if (body->mass_from_density) body->mass_kg = material.density_kg_m3 * body->size_m.prod();
}

// A deformable segment: two halves along x joined at the centre by the
// paper's prismatic + spherical joint.
void AddSegment(const JsonField& field, RobotModel* model) {
  const std::string name = field["name"].String();
  const Eigen::Vector3d size = Vector3(field["size_m"]);
  if (!(size.minCoeff() > 0)) field["size_m"].Fail("sizes must be positive");
  const Eigen::Vector3d center = Vector3(field["center_m"]);
  const bool deformable = field.BoolOr("deformable", false);
  double mass = -1;
  if (field.Has("mass_kg")) mass = field["mass_kg"].PositiveNumber();
  if (!deformable) {
    RobotBody body;
    body.name = name;
    body.size_m = size;
    body.center_m = center;
    body.mass_from_density = mass < 0;
    body.mass_kg = mass;
    model->bodies.push_back(body);
    return;
  }
  for (int half = 0; half < 2; ++half) {
    RobotBody body;
    body.name = name + (half == 0 ? ".back" : ".front");
    body.size_m = {size.x() / 2, size.y(), size.z()};
    body.center_m = center + Eigen::Vector3d((half == 0 ? -1 : 1) * size.x() / 4, 0, 0);
    body.mass_from_density = mass < 0;
    body.mass_kg = mass / 2;
    model->bodies.push_back(body);
  }
  RobotJoint joint;
  joint.name = name;
  joint.type = JointType::kPrismaticSpherical;
  joint.body_a = static_cast<int>(model->bodies.size()) - 2;
  joint.body_b = static_cast<int>(model->bodies.size()) - 1;
  joint.anchor_m = center;
  joint.axis = {1, 0, 0};
  joint.up = {0, 0, 1};
  std::vector<double> limits{-0.3, 0.3};
  if (field.Has("strain_limits")) limits = field["strain_limits"].Numbers(2);
  if (!(limits[0] <= 0 && limits[1] >= 0 && limits[0] > -1)) {
    field["strain_limits"].Fail("must be [compression <= 0, extension >= 0] with compression > -1");
  }
  joint.min_extension_m = limits[0] * size.x();
  joint.max_extension_m = limits[1] * size.x();
  if (field.Has("spring")) {
    joint.spring = ParseSpring(field["spring"]);
  } else {
    joint.section = {true, size.x(), size.y(), size.z()};
  }
  model->joints.push_back(joint);
}

void AddJoint(const JsonField& field, RobotModel* model) {
  RobotJoint joint;
  joint.name = field["name"].String();
  joint.type = ParseJointType(field["type"]);
  joint.body_a = BodyIndex(*model, field["body_a"]);
  joint.body_b = BodyIndex(*model, field["body_b"]);
  if (joint.body_a == joint.body_b) field["body_b"].Fail("a joint needs two different bodies");
  joint.anchor_m = Vector3(field["anchor_m"]);
  if (field.Has("axis")) joint.axis = UnitVector(field["axis"]);
  if (field.Has("up")) joint.up = UnitVector(field["up"]);
  // Make up exactly perpendicular to the axis.
  joint.up -= joint.up.dot(joint.axis) * joint.axis;
  if (!(joint.up.norm() > 1e-6)) field["up"].Fail("must not be parallel to the axis");
  joint.up.normalize();
  if (field.Has("extension_limits_m")) {
    if (joint.type != JointType::kPrismaticSpherical) field["extension_limits_m"].Fail("only prismatic joints slide");
    const std::vector<double> limits = field["extension_limits_m"].Numbers(2);
    if (!(limits[0] <= 0 && limits[1] >= 0)) field["extension_limits_m"].Fail("must be [min <= 0, max >= 0]");
    joint.min_extension_m = limits[0];
    joint.max_extension_m = limits[1];
  }
  if (field.Has("section_m") == field.Has("spring")) field.Fail("give exactly one of 'section_m' and 'spring'");
  if (field.Has("section_m")) joint.section = ParseSection(field["section_m"]);
  if (field.Has("spring")) joint.spring = ParseSpring(field["spring"]);
  model->joints.push_back(joint);
}

void AddActuator(const JsonField& field, RobotModel* model) {
  RobotActuator actuator;
  actuator.name = field["name"].String();
  actuator.body_a = BodyIndex(*model, field["body_a"]);
  actuator.body_b = BodyIndex(*model, field["body_b"]);
  if (actuator.body_a == actuator.body_b) field["body_b"].Fail("an actuator needs two different bodies");
  actuator.point_a_m = Vector3(field["point_a_m"]);
  actuator.point_b_m = Vector3(field["point_b_m"]);
  const double rest = (actuator.point_b_m - actuator.point_a_m).norm();
  if (!(rest > 1e-6)) field["point_b_m"].Fail("the attachment points must be apart");
  actuator.force_n = field["force_n"].PositiveNumber();
  actuator.rise_time_s = field.Has("rise_time_s") ? field["rise_time_s"].NonNegativeNumber() : 0.0;
  actuator.min_length_m = field.Has("min_length_m") ? field["min_length_m"].PositiveNumber() : rest;
  actuator.max_length_m = field["max_length_m"].PositiveNumber();
  if (!(actuator.min_length_m <= rest * (1 + 1e-9) && rest <= actuator.max_length_m)) {
    field.Fail("the rest length " + FormatNumber(rest) + " m must lie in [min_length_m " +
               FormatNumber(actuator.min_length_m) + ", max_length_m " + FormatNumber(actuator.max_length_m) + "]");
  }
  actuator.spring_n_m = field["spring_n_m"].NonNegativeNumber();
  actuator.damping_n_s_m = field.Has("damping_n_s_m") ? field["damping_n_s_m"].NonNegativeNumber() : 0.0;
  model->actuators.push_back(actuator);
}

template <typename T>
void CheckUniqueNames(const std::vector<T>& items, const JsonField& field) {
  std::set<std::string> seen;
  for (const T& item : items) {
    if (item.name.empty()) field.Fail("names must not be empty");
    if (!seen.insert(item.name).second) field.Fail("the name '" + item.name + "' is used twice");
  }
}

}  // namespace

const char* JointTypeName(JointType type) {
  switch (type) {
    case JointType::kFixed:
      return "fixed";
    case JointType::kHinge:
      return "hinge";
    case JointType::kSpherical:
      return "spherical";
    case JointType::kPrismaticSpherical:
      return "prismatic_spherical";
  }
  return "?";
}

double RobotModel::total_mass_kg() const {
  double mass = 0;
  for (const RobotBody& body : bodies) mass += body.mass_kg;
  return mass;
}

int RobotModel::FindBody(const std::string& body_name) const {
  for (size_t i = 0; i < bodies.size(); ++i) {
    if (bodies[i].name == body_name) return static_cast<int>(i);
  }
  return -1;
}

JointSpring SectionSpring(const JointSection& section, const RobotMaterial& material) {
  const double e = material.youngs_modulus_pa;
  const double g = e / (2 * (1 + material.poisson_ratio));
  const double l = section.length_m, w = section.width_m, h = section.height_m;
  // Saint-Venant torsion constant of a rectangle, a >= b (Roark, table 10.7).
  const double a = std::max(w, h) / 2, b = std::min(w, h) / 2;
  const double torsion = a * b * b * b * (16.0 / 3 - 3.36 * (b / a) * (1 - std::pow(b / a, 4) / 12));
  JointSpring spring;
  spring.linear_n_m = e * w * h / l;
  spring.bend_n_m_rad = {e * w * h * h * h / 12 / l, e * h * w * w * w / 12 / l};
  spring.twist_n_m_rad = g * torsion / l;
  spring.linear_damping_n_s_m = material.damping_s * spring.linear_n_m;
  spring.bend_damping_n_m_s_rad = material.damping_s * spring.bend_n_m_rad;
  spring.twist_damping_n_m_s_rad = material.damping_s * spring.twist_n_m_rad;
  return spring;
}

RobotModel WithMaterial(const RobotModel& model, const RobotMaterial& material) {
  RobotModel result = model;
  result.material = material;
  for (RobotBody& body : result.bodies) FillMass(material, &body);
  for (RobotJoint& joint : result.joints) {
    if (joint.section.present) joint.spring = SectionSpring(joint.section, material);
  }
  return result;
}

double CriticalDamping(double stiffness, double mass) { return 2 * std::sqrt(stiffness * mass); }

Eigen::Vector3d BoxInertia(const RobotBody& body) {
  const Eigen::Vector3d s = body.size_m;
  return body.mass_kg / 12 *
         Eigen::Vector3d(s.y() * s.y() + s.z() * s.z(), s.x() * s.x() + s.z() * s.z(), s.x() * s.x() + s.y() * s.y());
}

CornerSpheres BodyCornerSpheres(const RobotBody& body) {
  CornerSpheres spheres;
  spheres.radius_m = std::min(2e-3, body.size_m.minCoeff() / 4);
  for (int corner = 0; corner < 8; ++corner) {
    const Eigen::Vector3d sign((corner & 1) ? 1 : -1, (corner & 2) ? 1 : -1, (corner & 4) ? 1 : -1);
    spheres.centers_m[corner] = (body.size_m / 2 - Eigen::Vector3d::Constant(spheres.radius_m)).cwiseProduct(sign);
  }
  return spheres;
}

std::vector<JointModeEstimate> EstimateJointModes(const RobotModel& model) {
  // Central inertia of a box about `axis`.
  auto central = [](const RobotBody& body, const Eigen::Vector3d& axis) {
    return axis.cwiseAbs2().dot(BoxInertia(body));
  };
  // Relative rotation about `axis` of two bodies pinned at the anchor and
  // otherwise free: with the pin's motion eliminated by momentum, the
  // kinetic energy is 1/2 w^T M w, w = (w_a, w_b), with
  //   M = [I_a + mu |s_a|^2, -mu s_a.s_b; -mu s_a.s_b, I_b + mu |s_b|^2],
  // s = axis x (centre - anchor), mu the reduced mass; a spring on
  // w_b - w_a then sees the inertia 1 / (e^T M^-1 e), e = (-1, 1).
  auto pinned_pair = [&](const RobotBody& a, const RobotBody& b, const Eigen::Vector3d& anchor,
                         const Eigen::Vector3d& axis) {
    const double mu = a.mass_kg * b.mass_kg / (a.mass_kg + b.mass_kg);
    const Eigen::Vector3d sa = axis.cross(a.center_m - anchor), sb = axis.cross(b.center_m - anchor);
    Eigen::Matrix2d m;
    m << central(a, axis) + mu * sa.squaredNorm(), -mu * sa.dot(sb), -mu * sa.dot(sb),
        central(b, axis) + mu * sb.squaredNorm();
    const Eigen::Vector2d e(-1, 1);
    return 1 / e.dot(m.inverse() * e);
  };
  std::vector<JointModeEstimate> modes;
  for (const RobotJoint& joint : model.joints) {
    const RobotBody& a = model.bodies[joint.body_a];
    const RobotBody& b = model.bodies[joint.body_b];
    const Eigen::Vector3d side = joint.up.cross(joint.axis);
    auto add = [&](const char* dof, double k, double c, double m) {
      if (!(k > 0)) return;
      JointModeEstimate mode;
      mode.joint = joint.name;
      mode.dof = dof;
      mode.stiffness = k;
      mode.damping = c;
      mode.effective_inertia = m;
      mode.natural_frequency_hz = std::sqrt(k / m) / (2 * M_PI);
      mode.damping_ratio = c / CriticalDamping(k, m);
      modes.push_back(mode);
    };
    const JointSpring& s = joint.spring;
    if (joint.type == JointType::kPrismaticSpherical) {
      add("axial", s.linear_n_m, s.linear_damping_n_s_m, a.mass_kg * b.mass_kg / (a.mass_kg + b.mass_kg));
    }
    if (joint.type != JointType::kFixed) {
      add("twist", s.twist_n_m_rad, s.twist_damping_n_m_s_rad, pinned_pair(a, b, joint.anchor_m, joint.axis));
    }
    if (joint.type == JointType::kSpherical || joint.type == JointType::kPrismaticSpherical) {
      add("bend_y", s.bend_n_m_rad[0], s.bend_damping_n_m_s_rad[0], pinned_pair(a, b, joint.anchor_m, side));
      add("bend_z", s.bend_n_m_rad[1], s.bend_damping_n_m_s_rad[1], pinned_pair(a, b, joint.anchor_m, joint.up));
    }
  }
  return modes;
}

RobotModel ParseRobotJson(const std::string& text, const std::string& origin) {
  const Json json = ParseJsonText(text, origin);
  const JsonField root(json, origin);
  RequireFormat(root, "softlab.robot/1", "robot");
  RobotModel model;
  model.name = root["name"].String();
  model.description = root.StringOr("description", "");
  model.gravity_m_s2 = root.Has("gravity_m_s2") ? root["gravity_m_s2"].NonNegativeNumber() : 9.81;
  if (root.Has("ground")) {
    const JsonField ground = root["ground"];
    model.ground.friction = ground["friction"].NonNegativeNumber();
    model.ground.restitution = ground.Has("restitution") ? ground["restitution"].NonNegativeNumber() : 0.0;
    if (model.ground.restitution > 1) ground["restitution"].Fail("must be in [0, 1]");
    model.ground.contact_stiffness_n_m =
        ground.Has("contact_stiffness_n_m") ? ground["contact_stiffness_n_m"].NonNegativeNumber() : 0.0;
    model.ground.contact_damping_n_s_m =
        ground.Has("contact_damping_n_s_m") ? ground["contact_damping_n_s_m"].NonNegativeNumber() : 0.0;
  }
  model.material = ParseRobotMaterial(root["material"], 0.0);

  const JsonField segments = root["segments"];
  if (segments.size() == 0) segments.Fail("a robot needs at least one segment");
  for (size_t i = 0; i < segments.size(); ++i) AddSegment(segments.At(i), &model);
  CheckUniqueNames(model.bodies, segments);
  if (root.Has("joints")) {
    const JsonField joints = root["joints"];
    for (size_t i = 0; i < joints.size(); ++i) AddJoint(joints.At(i), &model);
    CheckUniqueNames(model.joints, joints);
  }
  if (root.Has("actuators")) {
    const JsonField actuators = root["actuators"];
    for (size_t i = 0; i < actuators.size(); ++i) AddActuator(actuators.At(i), &model);
    CheckUniqueNames(model.actuators, actuators);
  }
  const JsonField markers = root["markers"];
  for (size_t i = 0; i < markers.size(); ++i) {
    RobotMarker marker;
    marker.name = markers.At(i)["name"].String();
    marker.body = BodyIndex(model, markers.At(i)["body"]);
    marker.position_m = Vector3(markers.At(i)["position_m"]);
    model.markers.push_back(marker);
  }
  CheckUniqueNames(model.markers, markers);
  for (const RobotBody& body : model.bodies) {
    if (body.center_m.z() - body.size_m.z() / 2 < -1e-9) {
      segments.Fail("body '" + body.name + "' starts below the ground (z = 0)");
    }
  }
  model = WithMaterial(model, model.material);
  model.source_sha256 = Sha256Hex(text);
  return model;
}

RobotModel ReadRobotFile(const std::string& path) { return ParseRobotJson(ReadFileBytes(path), path); }

void CheckRobotScales(const std::string& robot, const RobotScales& scales) {
  for (double scale : {scales.friction, scales.force, scales.stiffness, scales.damping, scales.rise_time,
                       scales.heating, scales.cooling}) {
    if (!(scale > 0) || !std::isfinite(scale)) {
      throw InputError("robot '" + robot + "': a scale must be positive and finite, not " + FormatNumber(scale));
    }
  }
}

RobotModel ScaledRobot(const RobotModel& model, const RobotScales& scales) {
  CheckRobotScales(model.name, scales);
  if (scales.heating != 1 || scales.cooling != 1) {
    throw InputError("robot '" + model.name + "' has no SMA wires whose heating or cooling time could be scaled");
  }
  RobotMaterial material = model.material;
  material.youngs_modulus_pa *= scales.stiffness;
  material.damping_s *= scales.damping;
  RobotModel scaled = WithMaterial(model, material);
  scaled.ground.friction *= scales.friction;
  for (RobotActuator& actuator : scaled.actuators) {
    actuator.force_n *= scales.force;
    actuator.rise_time_s *= scales.rise_time;
  }
  return scaled;
}

}  // namespace softlab
