#include "rigid_tree.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>

#include "softlab/core/error.h"
#include "softlab/core/io.h"

namespace softlab {
namespace {

// Rows are made for contacts and limits closer than this (plus what the
// bodies travel in one step), so that none is crossed unseen within a step.
constexpr double kReach = 2e-3;  // m
// The augmented Lagrangian's penalty per row: this many times the mass of
// the row's body (kg: the rows are velocities, the multipliers impulses).
// Larger takes fewer multiplier passes and more Newton iterations in each;
// the result depends on it only through the tolerance. Measured on the
// pneumatic robot's wave at 2 and 5 ms: 100 is the fastest of 10-10^4.
constexpr double kPenaltyMasses = 100.0;

Eigen::Isometry3d Frame(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& origin) {
  Eigen::Isometry3d x = Eigen::Isometry3d::Identity();
  x.linear() = rotation;
  x.translation() = origin;
  return x;
}

Eigen::Isometry3d RestFrame(const RobotBody& body) { return Frame(Eigen::Matrix3d::Identity(), body.center_m); }

// The joint frame at rest: x = axis, z = up, y = z x x.
Eigen::Isometry3d JointFrame(const RobotJoint& joint) {
  Eigen::Matrix3d basis;
  basis.col(0) = joint.axis;
  basis.col(1) = joint.up.cross(joint.axis);
  basis.col(2) = joint.up;
  return Frame(basis, joint.anchor_m);
}

struct Coordinate {
  bool slide;
  int axis;
  double stiffness;
  double damping;
};

// A joint's coordinates in its own order: the slide, then twist, bending
// about y and about z.
std::vector<Coordinate> JointCoordinates(const RobotJoint& joint) {
  const JointSpring& s = joint.spring;
  const Coordinate twist{false, 0, s.twist_n_m_rad, s.twist_damping_n_m_s_rad};
  const Coordinate bend_y{false, 1, s.bend_n_m_rad[0], s.bend_damping_n_m_s_rad[0]};
  const Coordinate bend_z{false, 2, s.bend_n_m_rad[1], s.bend_damping_n_m_s_rad[1]};
  switch (joint.type) {
    case JointType::kFixed: return {};
    case JointType::kHinge: return {twist};
    case JointType::kSpherical: return {twist, bend_y, bend_z};
    case JointType::kPrismaticSpherical:
      return {{true, 0, s.linear_n_m, s.linear_damping_n_s_m}, twist, bend_y, bend_z};
  }
  return {};
}

// The body whose farthest body is fewest joints away, among `members`.
int CentreOf(const std::vector<int>& members, const std::vector<std::vector<int>>& neighbours) {
  int best = members[0], best_eccentricity = std::numeric_limits<int>::max();
  for (int start : members) {
    std::vector<int> distance(neighbours.size(), -1);
    std::vector<int> queue{start};
    distance[start] = 0;
    int eccentricity = 0;
    for (size_t k = 0; k < queue.size(); ++k) {
      for (int next : neighbours[queue[k]]) {
        if (distance[next] >= 0) continue;
        distance[next] = distance[queue[k]] + 1;
        eccentricity = std::max(eccentricity, distance[next]);
        queue.push_back(next);
      }
    }
    if (eccentricity < best_eccentricity) {
      best_eccentricity = eccentricity;
      best = start;
    }
  }
  return best;
}

}  // namespace

RigidTree::RigidTree(const RobotModel& model, const RigidTreeOptions& options) : model_(model), options_(options) {
  const int bodies = static_cast<int>(model.bodies.size());
  std::vector<std::vector<int>> joints_of(bodies), neighbours(bodies);
  for (size_t j = 0; j < model.joints.size(); ++j) {
    const RobotJoint& joint = model.joints[j];
    joints_of[joint.body_a].push_back(static_cast<int>(j));
    joints_of[joint.body_b].push_back(static_cast<int>(j));
    neighbours[joint.body_a].push_back(joint.body_b);
    neighbours[joint.body_b].push_back(joint.body_a);
  }
  link_of_body_.assign(bodies, -1);
  joint_link_.assign(model.joints.size(), -1);
  joint_dofs_.assign(model.joints.size(), {});
  std::vector<int> link_joint;  // per link: the joint to its parent
  int coordinates = 0;
  std::vector<bool> seen(bodies, false);
  for (int start = 0; start < bodies; ++start) {
    if (seen[start]) continue;
    std::vector<int> members{start};
    seen[start] = true;
    for (size_t k = 0; k < members.size(); ++k) {
      for (int next : neighbours[members[k]]) {
        if (!seen[next]) {
          seen[next] = true;
          members.push_back(next);
        }
      }
    }
    // Breadth first from the group's centre.
    Link root;
    root.body = CentreOf(members, neighbours);
    root.group = roots_;
    // The group's first three coordinates are its centre of mass, not its root's.
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    double mass = 0;
    for (int member : members) {
      centre += model.bodies[member].mass_kg * model.bodies[member].center_m;
      mass += model.bodies[member].mass_kg;
    }
    root_pose_.push_back(Frame(Eigen::Matrix3d::Identity(), centre / mass));
    group_mass_.push_back(mass);
    ++roots_;
    const size_t first = links_.size();
    link_of_body_[root.body] = static_cast<int>(links_.size());
    links_.push_back(root);
    link_joint.push_back(-1);
    for (size_t k = first; k < links_.size(); ++k) {
      const int body = links_[k].body;
      for (int j : joints_of[body]) {
        if (j == link_joint[k]) continue;
        const RobotJoint& joint = model.joints[j];
        const int other = joint.body_a == body ? joint.body_b : joint.body_a;
        if (link_of_body_[other] >= 0) {
          throw InputError("robot '" + model.name + "': joint '" + joint.name + "' closes a loop of joints; the " +
                           "softlab-rigid model needs joints that form a tree (use --model bullet)");
        }
        Link link;
        link.body = other;
        link.parent = static_cast<int>(k);
        link.group = root.group;
        const Eigen::Isometry3d joint_frame = JointFrame(joint);
        link.parent_to_joint = RestFrame(model.bodies[body]).inverse() * joint_frame;
        link.joint_to_body = joint_frame.inverse() * RestFrame(model.bodies[other]);
        // From body a to body b the joint's motion is its coordinates in order; the
        // other way, its inverse: the same coordinates in reverse order, negated.
        const bool reversed = joint.body_a != body;
        const std::vector<Coordinate> list = JointCoordinates(joint);
        std::vector<Dof> dofs;
        for (size_t c = 0; c < list.size(); ++c) {
          Dof dof;
          dof.slide = list[c].slide;
          dof.axis = list[c].axis;
          dof.sign = reversed ? -1.0 : 1.0;
          dof.coordinate = coordinates + static_cast<int>(c);
          dof.stiffness = list[c].stiffness;
          dof.damping = list[c].damping;
          dofs.push_back(dof);
        }
        coordinates += static_cast<int>(list.size());
        if (reversed) std::reverse(dofs.begin(), dofs.end());
        link.dofs = dofs;
        for (size_t d = 0; d < dofs.size(); ++d) {
          joint_dofs_[j].push_back(reversed ? static_cast<int>(dofs.size() - 1 - d) : static_cast<int>(d));
        }
        joint_link_[j] = static_cast<int>(links_.size());
        link_of_body_[other] = static_cast<int>(links_.size());
        links_.push_back(link);
        link_joint.push_back(j);
      }
    }
  }
  // Velocities group by group: the root's 6, then each link's coordinates in
  // order. With the group's centre of mass as its coordinates, every joint of
  // the group moves every body of it (the others shift to keep the centre),
  // so a body's path is its whole group, a contiguous range.
  std::vector<int> group_start(roots_, 0), group_size(roots_, 6);
  for (const Link& link : links_) group_size[link.group] += static_cast<int>(link.dofs.size());
  for (int g = 1; g < roots_; ++g) group_start[g] = group_start[g - 1] + group_size[g - 1];
  std::vector<int> next(group_start);
  for (int& index : next) index += 6;
  for (Link& link : links_) {
    link.root_velocity = group_start[link.group];
    for (Dof& dof : link.dofs) dof.velocity = next[link.group]++;
  }
  for (int g = 0; g < roots_; ++g) {
    group_path_.emplace_back();
    for (int i = 0; i < group_size[g]; ++i) group_path_.back().push_back(group_start[g] + i);
  }
  for (Link& link : links_) link.path = group_path_[link.group];
  coordinates_ = Eigen::VectorXd::Zero(coordinates);
  velocity_ = Eigen::VectorXd::Zero(6 * roots_ + coordinates);

  // Contact spheres at the boxes' corners, as the Bullet world has them.
  sphere_radius_.resize(bodies);
  for (int b = 0; b < bodies; ++b) {
    const CornerSpheres corners = BodyCornerSpheres(model.bodies[b]);
    sphere_radius_[b] = corners.radius_m;
    for (const Eigen::Vector3d& center : corners.centers_m) spheres_.push_back({b, center});
    inertia_.push_back(BoxInertia(model.bodies[b]));
  }
  std::vector<std::vector<bool>> joined(bodies, std::vector<bool>(bodies, false));
  for (const RobotJoint& joint : model.joints) {
    joined[joint.body_a][joint.body_b] = joined[joint.body_b][joint.body_a] = true;
  }
  for (int a = 0; a < bodies; ++a) {
    for (int b = a + 1; b < bodies; ++b) {
      if (!joined[a][b]) touching_pairs_.push_back({a, b});
    }
  }
  for (const RobotMarker& marker : model.markers) {
    marker_local_.push_back(RestFrame(model.bodies[marker.body]).inverse() * marker.position_m);
  }
  for (const RobotActuator& actuator : model.actuators) {
    actuator_a_local_.push_back(RestFrame(model.bodies[actuator.body_a]).inverse() * actuator.point_a_m);
    actuator_b_local_.push_back(RestFrame(model.bodies[actuator.body_b]).inverse() * actuator.point_b_m);
  }
  valve_on_.assign(model.actuators.size(), false);
  valve_switch_s_.assign(model.actuators.size(), std::numeric_limits<double>::infinity());
  pressure_.assign(model.actuators.size(), 0.0);
  Kinematics();
}

void RigidTree::Kinematics() {
  pose_.assign(model_.bodies.size(), Eigen::Isometry3d::Identity());
  dof_axis_.assign(links_.size(), {});
  dof_origin_.assign(links_.size(), {});
  dof_mean_.assign(links_.size(), {});
  // First with each root at the origin, then every group shifted so that its
  // centre of mass is at its coordinates.
  int root = 0;
  for (size_t k = 0; k < links_.size(); ++k) {
    const Link& link = links_[k];
    if (link.parent < 0) {
      pose_[link.body] = Frame(root_pose_[root++].linear(), Eigen::Vector3d::Zero());
      continue;
    }
    Eigen::Isometry3d x = pose_[links_[link.parent].body] * link.parent_to_joint;
    for (const Dof& dof : link.dofs) {
      const Eigen::Vector3d axis = x.linear().col(dof.axis);
      const double q = dof.sign * coordinates_[dof.coordinate];
      dof_origin_[k].push_back(x.translation());
      dof_axis_[k].push_back(dof.sign * axis);
      if (dof.slide) {
        x.translation() += q * axis;
      } else {
        x.linear() = x.linear() * Eigen::AngleAxisd(q, Eigen::Vector3d::Unit(dof.axis)).toRotationMatrix();
      }
    }
    dof_origin_[k].push_back(x.translation());  // the joint frame's origin after its motion
    pose_[link.body] = x * link.joint_to_body;
  }
  std::vector<Eigen::Vector3d> moment(roots_, Eigen::Vector3d::Zero());
  for (const Link& link : links_) {
    moment[link.group] += model_.bodies[link.body].mass_kg * pose_[link.body].translation();
  }
  for (size_t k = 0; k < links_.size(); ++k) {
    const int group = links_[k].group;
    const Eigen::Vector3d shift = root_pose_[group].translation() - moment[group] / group_mass_[group];
    pose_[links_[k].body].translation() += shift;
    for (Eigen::Vector3d& origin : dof_origin_[k]) origin += shift;
  }
  // Per coordinate, the mean over the group's mass of the linear velocity it
  // gives (a x (x - o) on the bodies it carries, a for a slide): what the
  // others move back by to keep the centre of mass. The carried bodies are
  // the link's subtree: sums of mass and first moment from the leaves up.
  std::vector<double> subtree_mass(links_.size());
  std::vector<Eigen::Vector3d> subtree_moment(links_.size());
  for (size_t k = 0; k < links_.size(); ++k) {
    subtree_mass[k] = model_.bodies[links_[k].body].mass_kg;
    subtree_moment[k] = subtree_mass[k] * pose_[links_[k].body].translation();
  }
  for (size_t k = links_.size(); k-- > 0;) {
    if (links_[k].parent < 0) continue;
    subtree_mass[links_[k].parent] += subtree_mass[k];
    subtree_moment[links_[k].parent] += subtree_moment[k];
  }
  for (size_t k = 0; k < links_.size(); ++k) {
    const double total = group_mass_[links_[k].group];
    for (size_t d = 0; d < links_[k].dofs.size(); ++d) {
      const Eigen::Vector3d& axis = dof_axis_[k][d];
      const Eigen::Vector3d arm = subtree_moment[k] - subtree_mass[k] * dof_origin_[k][d];
      dof_mean_[k].push_back(links_[k].dofs[d].slide ? Eigen::Vector3d(axis * (subtree_mass[k] / total))
                                                     : Eigen::Vector3d(axis.cross(arm) / total));
    }
  }
  jacobian_.setZero(6 * static_cast<int>(model_.bodies.size()), velocity_.size());
  for (size_t i = 0; i < model_.bodies.size(); ++i) {
    const std::vector<int>& path = links_[link_of_body_[i]].path;
    jacobian_.block(6 * i, path.front(), 6, path.size()) = PointJacobian(static_cast<int>(i), pose_[i].translation());
  }
}

Eigen::Matrix<double, 3, Eigen::Dynamic> RigidTree::PointVelocityJacobian(int body, const Eigen::Vector3d& point) const {
  // v + w x r = v - [r]x w, r from the body's centre of mass.
  const Eigen::Vector3d r = point - pose_[body].translation();
  Eigen::Matrix3d cross;
  cross << 0, -r.z(), r.y(), r.z(), 0, -r.x(), -r.y(), r.x(), 0;
  return jacobian_.middleRows<3>(6 * body) - cross * jacobian_.middleRows<3>(6 * body + 3);
}

Eigen::Matrix<double, 6, Eigen::Dynamic> RigidTree::PointJacobian(int body, const Eigen::Vector3d& point) const {
  const Link& link = links_[link_of_body_[body]];
  const int group = link.group;
  Eigen::Matrix<double, 6, Eigen::Dynamic> j(6, link.path.size());
  j.setZero();
  // Root: the group's centre-of-mass velocity, then its angular velocity (world).
  const Eigen::Vector3d arm = point - root_pose_[group].translation();
  for (int i = 0; i < 3; ++i) {
    j(i, i) = 1.0;
    const Eigen::Vector3d e = Eigen::Vector3d::Unit(i);
    j.block<3, 1>(0, 3 + i) = e.cross(arm);
    j.block<3, 1>(3, 3 + i) = e;
  }
  // Every coordinate of the group moves the point back by its mean; those of
  // the joints from the root down to the body also move it with them.
  std::vector<bool> carries(links_.size(), false);
  for (int l = link_of_body_[body]; l >= 0; l = links_[l].parent) carries[l] = true;
  int column = 6;
  for (size_t k = 0; k < links_.size(); ++k) {
    const Link& l = links_[k];
    if (l.group != link.group) continue;
    for (size_t d = 0; d < l.dofs.size(); ++d, ++column) {
      j.block<3, 1>(0, column) = -dof_mean_[k][d];
      if (!carries[k]) continue;
      const Eigen::Vector3d& axis = dof_axis_[k][d];
      if (l.dofs[d].slide) {
        j.block<3, 1>(0, column) += axis;
      } else {
        j.block<3, 1>(0, column) += axis.cross(point - dof_origin_[k][d]);
        j.block<3, 1>(3, column) = axis;
      }
    }
  }
  return j;
}

Eigen::Vector3d RigidTree::CenterOfMass() const {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  double mass = 0;
  for (size_t i = 0; i < model_.bodies.size(); ++i) {
    sum += model_.bodies[i].mass_kg * pose_[i].translation();
    mass += model_.bodies[i].mass_kg;
  }
  return sum / mass;
}

Eigen::Vector3d RigidTree::MarkerPosition(int i) const { return pose_[model_.markers[i].body] * marker_local_[i]; }

double RigidTree::ActuatorLength(int i) const {
  const RobotActuator& a = model_.actuators[i];
  return (pose_[a.body_b] * actuator_b_local_[i] - pose_[a.body_a] * actuator_a_local_[i]).norm();
}

double RigidTree::JointExtension(int i) const {
  if (model_.joints[i].type != JointType::kPrismaticSpherical) return 0.0;
  const Link& link = links_[joint_link_[i]];
  return coordinates_[link.dofs[joint_dofs_[i][0]].coordinate];
}

Eigen::Vector3d RigidTree::JointRotation(int i) const {
  const RobotJoint& joint = model_.joints[i];
  const Eigen::Isometry3d frame = JointFrame(joint);
  const Eigen::Matrix3d a = pose_[joint.body_a].linear() * frame.linear();
  const Eigen::Matrix3d b = pose_[joint.body_b].linear() * frame.linear();
  const Eigen::AngleAxisd relative(a.transpose() * b);
  return relative.angle() * relative.axis();
}

void RigidTree::SetActuator(int i, bool on, double switch_after_s) {
  valve_on_[i] = on;
  valve_switch_s_[i] = switch_after_s;
}

// Everything below works on dense matrices over all velocities and on
// every body's twist (jacobian_): a robot of a few dozen coordinates factors
// in microseconds.

namespace {

// Two unit vectors completing n to a right-handed basis.
void Tangents(const Eigen::Vector3d& n, Eigen::Vector3d* t1, Eigen::Vector3d* t2) {
  const Eigen::Vector3d helper = std::abs(n.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  *t1 = (helper - helper.dot(n) * n).normalized();
  *t2 = n.cross(*t1);
}

}  // namespace

double RigidTree::ActuatorLengthAndJacobian(int i, Eigen::RowVectorXd* jacobian) const {
  const RobotActuator& a = model_.actuators[i];
  const Eigen::Vector3d pa = pose_[a.body_a] * actuator_a_local_[i];
  const Eigen::Vector3d pb = pose_[a.body_b] * actuator_b_local_[i];
  const Eigen::Vector3d d = pb - pa;
  const double length = d.norm();
  const Eigen::Vector3d u = length > 1e-12 ? Eigen::Vector3d(d / length) : Eigen::Vector3d::UnitX();
  *jacobian = u.transpose() * (PointVelocityJacobian(a.body_b, pb) - PointVelocityJacobian(a.body_a, pa));
  return length;
}

void RigidTree::BodyMotion(std::vector<Eigen::Vector3d>* velocity, std::vector<Eigen::Vector3d>* angular,
                           std::vector<Eigen::Vector3d>* acceleration,
                           std::vector<Eigen::Vector3d>* angular_acceleration) const {
  const size_t bodies = model_.bodies.size();
  velocity->assign(bodies, Eigen::Vector3d::Zero());
  angular->assign(bodies, Eigen::Vector3d::Zero());
  acceleration->assign(bodies, Eigen::Vector3d::Zero());
  angular_acceleration->assign(bodies, Eigen::Vector3d::Zero());
  for (size_t k = 0; k < links_.size(); ++k) {
    const Link& link = links_[k];
    if (link.parent < 0) {
      // Relative to the root's centre first (its linear velocity and acceleration zero).
      (*angular)[link.body] = velocity_.segment<3>(link.root_velocity + 3);
      continue;
    }
    const int parent = links_[link.parent].body;
    const Eigen::Vector3d c_parent = pose_[parent].translation();
    Eigen::Vector3d w = (*angular)[parent], alpha = (*angular_acceleration)[parent];
    // The joint's origin, a point of the parent.
    Eigen::Vector3d origin = dof_origin_[k][0];
    Eigen::Vector3d r = origin - c_parent;
    Eigen::Vector3d v = (*velocity)[parent] + w.cross(r);
    Eigen::Vector3d a = (*acceleration)[parent] + alpha.cross(r) + w.cross(w.cross(r));
    for (size_t d = 0; d < link.dofs.size(); ++d) {
      const Eigen::Vector3d& axis = dof_axis_[k][d];
      const double rate = velocity_[link.dofs[d].velocity];
      if (link.dofs[d].slide) {
        const Eigen::Vector3d next = dof_origin_[k][d + 1];
        r = next - origin;
        a += alpha.cross(r) + w.cross(w.cross(r)) + 2 * w.cross(axis * rate);
        v += w.cross(r) + axis * rate;
        origin = next;
      } else {
        alpha += w.cross(axis) * rate;
        w += axis * rate;
      }
    }
    r = pose_[link.body].translation() - origin;
    (*velocity)[link.body] = v + w.cross(r);
    (*acceleration)[link.body] = a + alpha.cross(r) + w.cross(w.cross(r));
    (*angular)[link.body] = w;
    (*angular_acceleration)[link.body] = alpha;
  }
  // Then the group's centre of mass moves with its coordinates' velocity, and
  // at zero generalised acceleration does not accelerate.
  std::vector<Eigen::Vector3d> mean_velocity(roots_, Eigen::Vector3d::Zero()), mean_acceleration = mean_velocity;
  for (const Link& link : links_) {
    const double share = model_.bodies[link.body].mass_kg / group_mass_[link.group];
    mean_velocity[link.group] += share * (*velocity)[link.body];
    mean_acceleration[link.group] += share * (*acceleration)[link.body];
  }
  for (const Link& link : links_) {
    const int group = link.group;
    (*velocity)[link.body] += velocity_.segment<3>(link.root_velocity) - mean_velocity[group];
    (*acceleration)[link.body] -= mean_acceleration[group];
  }
}

void RigidTree::BuildRows(const std::vector<Eigen::Vector3d>& velocity, const std::vector<Eigen::Vector3d>& angular,
                          std::vector<Row>* rows) const {
  rows->clear();
  const double h = options_.dt_s;
  const double mu = model_.ground.friction;
  std::vector<double> reach(model_.bodies.size());
  for (size_t b = 0; b < model_.bodies.size(); ++b) {
    reach[b] = kReach + h * (velocity[b].norm() + angular[b].norm() * model_.bodies[b].size_m.norm() / 2);
  }
  // The ground: normal z, tangents x and y.
  for (size_t s = 0; s < spheres_.size(); ++s) {
    const int b = spheres_[s].body;
    const Eigen::Vector3d centre = pose_[b] * spheres_[s].local;
    const double gap = centre.z() - sphere_radius_[b];
    if (gap > reach[b]) continue;
    // Rates (normal z, then x and y) of the sphere's lowest point from the body's twist.
    const Eigen::Vector3d arm = Eigen::Vector3d(centre.x(), centre.y(), centre.z() - sphere_radius_[b]) -
                                pose_[b].translation();
    Row row;
    row.body = b;
    Eigen::Matrix<double, 3, 6> velocity_of_point;
    velocity_of_point.leftCols<3>().setIdentity();
    velocity_of_point.rightCols<3>() << 0, arm.z(), -arm.y(), -arm.z(), 0, arm.x(), arm.y(), -arm.x(), 0;
    row.point.row(0) = velocity_of_point.row(2);
    row.point.row(1) = velocity_of_point.row(0);
    row.point.row(2) = velocity_of_point.row(1);
    row.target = -gap / h;
    row.friction = mu;
    row.rho = kPenaltyMasses * model_.bodies[b].mass_kg;
    row.key = static_cast<int>(s);
    rows->push_back(row);
  }
  // Bodies not joined: sphere on sphere (friction mu^2, as Bullet combines two bodies' coefficients).
  const int spheres = static_cast<int>(spheres_.size());
  for (const auto& [a, b] : touching_pairs_) {
    const double bound_a = model_.bodies[a].size_m.norm() / 2, bound_b = model_.bodies[b].size_m.norm() / 2;
    if ((pose_[a].translation() - pose_[b].translation()).norm() > bound_a + bound_b + reach[a] + reach[b]) continue;
    for (int sa = 8 * a; sa < 8 * a + 8; ++sa) {
      const Eigen::Vector3d ca = pose_[a] * spheres_[sa].local;
      for (int sb = 8 * b; sb < 8 * b + 8; ++sb) {
        const Eigen::Vector3d cb = pose_[b] * spheres_[sb].local;
        const double distance = (ca - cb).norm();
        const double gap = distance - sphere_radius_[a] - sphere_radius_[b];
        if (gap > reach[a] + reach[b] || !(distance > 1e-12)) continue;
        const Eigen::Vector3d n = (ca - cb) / distance;  // from b to a
        Eigen::Vector3d t1, t2;
        Tangents(n, &t1, &t2);
        const Eigen::Vector3d point = cb + n * (sphere_radius_[b] + gap / 2);
        Eigen::Matrix3d basis;
        basis << n.transpose(), t1.transpose(), t2.transpose();
        Row row;
        row.jacobian = basis * (PointVelocityJacobian(a, point) - PointVelocityJacobian(b, point));
        row.target = -gap / h;
        row.friction = mu * mu;
        row.rho = kPenaltyMasses * std::min(model_.bodies[a].mass_kg, model_.bodies[b].mass_kg);
        row.key = spheres + sa * spheres + sb;
        rows->push_back(row);
      }
    }
  }
  // One-sided limits: J v >= -gap / h; keys after the contacts', two per joint and per actuator.
  auto limit = [&](const Eigen::RowVectorXd& j, double gap, double mass, int key) {
    Row row;
    row.jacobian = j;
    row.target = -gap / h;
    row.rho = kPenaltyMasses * mass;
    row.key = key;
    rows->push_back(row);
  };
  const int first_key = spheres + spheres * spheres;
  // Travel limits of prismatic joints.
  for (size_t i = 0; i < model_.joints.size(); ++i) {
    const RobotJoint& joint = model_.joints[i];
    if (joint.type != JointType::kPrismaticSpherical) continue;
    const Dof& slide = links_[joint_link_[i]].dofs[joint_dofs_[i][0]];
    const int coordinate = slide.coordinate, index = slide.velocity;
    const double s = coordinates_[coordinate];
    const double mass = model_.bodies[joint.body_b].mass_kg;
    const double step = h * std::abs(velocity_[index]) + kReach;
    Eigen::RowVectorXd j = Eigen::RowVectorXd::Zero(velocity_.size());
    j[index] = 1;
    const int key = first_key + 2 * static_cast<int>(i);
    if (s - joint.min_extension_m < step) limit(j, s - joint.min_extension_m, mass, key);
    if (joint.max_extension_m - s < step) limit(-j, joint.max_extension_m - s, mass, key + 1);
  }
  // Length limits of actuators.
  for (size_t i = 0; i < model_.actuators.size(); ++i) {
    const RobotActuator& actuator = model_.actuators[i];
    Eigen::RowVectorXd j;
    const double length = ActuatorLengthAndJacobian(static_cast<int>(i), &j);
    const double step = h * std::abs(j.dot(velocity_)) + kReach;
    const double mass = std::min(model_.bodies[actuator.body_a].mass_kg, model_.bodies[actuator.body_b].mass_kg);
    const int key = first_key + 2 * static_cast<int>(model_.joints.size() + i);
    if (length - actuator.min_length_m < step) limit(j, length - actuator.min_length_m, mass, key);
    if (actuator.max_length_m - length < step) limit(-j, actuator.max_length_m - length, mass, key + 1);
  }
}

void RigidTree::SolveRows(const Quadratic& a, const Eigen::VectorXd& b, std::vector<Row>* rows,
                          Eigen::VectorXd* v) {
  const int n = static_cast<int>(b.size());
  const size_t count = rows->size();
  const size_t bodies = model_.bodies.size();
  // Ground contacts act through their body's twist (its rows of jacobian_);
  // the other rows (contacts between bodies, limits) through their own
  // Jacobians, stacked in `other` from offset[r].
  std::vector<int> offset(count, -1), size(count, 3);
  std::vector<std::vector<int>> body_rows(bodies);
  std::vector<Eigen::Vector3d> lambda(count, Eigen::Vector3d::Zero());
  int others = 0;
  for (size_t r = 0; r < count; ++r) {
    const Row& row = (*rows)[r];
    if (row.body >= 0) {
      body_rows[row.body].push_back(static_cast<int>(r));
    } else {
      offset[r] = others;
      size[r] = static_cast<int>(row.jacobian.rows());
      others += size[r];
    }
    // Warm start: the multipliers of the same contact in the last step.
    const auto it = std::lower_bound(multipliers_.begin(), multipliers_.end(), row.key,
                                     [](const std::pair<int, Eigen::Vector3d>& m, int key) { return m.first < key; });
    if (it != multipliers_.end() && it->first == row.key) lambda[r] = it->second;
  }
  Eigen::MatrixXd other(others, n);
  for (size_t r = 0; r < count; ++r) {
    if (offset[r] >= 0) other.middleRows(offset[r], size[r]) = (*rows)[r].jacobian;
  }
  // A point's products with the bodies' Jacobian, the springs and the other
  // rows: the line search moves them along the step's instead of multiplying again.
  struct Products {
    Eigen::VectorXd twist, springs, other;
  };
  auto multiply = [&](const Eigen::VectorXd& x, Products* p) {
    p->twist.noalias() = jacobian_ * x;
    p->springs.noalias() = a.springs * x;
    p->other.noalias() = other * x;
  };
  // The rows' impulses f at velocity x for the multipliers: Signorini,
  // f_n = max(0, lambda_n - rho (J_n x - target)); Coulomb, f_t the projection of
  // lambda_t - rho J_t x on the disk of radius mu lambda_n. Per row, `trial`
  // holds lambda_t - rho J_t x and `state` bit 0 normal engaged, bit 1
  // sticking, bit 2 sliding. Returns the convex objective whose gradient is
  // a x - b - sum J^T f: (1 / 2 rho) (max(0, w_n)^2 + |w_t|^2 - dist(w_t, disk)^2) per row.
  std::vector<Eigen::Vector3d> force(count);
  std::vector<Eigen::Vector2d> trial(count);
  std::vector<int> state(count);
  auto evaluate = [&](const Eigen::VectorXd& x, const Products& p) {
    double value = 0.5 * (x.dot(a.diagonal.cwiseProduct(x)) + p.springs.squaredNorm()) - b.dot(x);
    for (size_t i = 0; i < bodies; ++i) {
      value += 0.5 * p.twist.segment<6>(6 * i).dot(a.mass[i] * p.twist.segment<6>(6 * i));
    }
    for (size_t r = 0; r < count; ++r) {
      const Row& row = (*rows)[r];
      Eigen::Vector3d rate = Eigen::Vector3d::Zero();
      if (row.body >= 0) {
        rate.noalias() = row.point * p.twist.segment<6>(6 * row.body);
      } else {
        rate.head(size[r]) = p.other.segment(offset[r], size[r]);
      }
      Eigen::Vector3d f = Eigen::Vector3d::Zero();
      int flags = 0;
      const double normal = lambda[r][0] - row.rho * (rate[0] - row.target);
      if (normal > 0) {
        f[0] = normal;
        flags |= 1;
        value += normal * normal / (2 * row.rho);
      }
      if (row.friction > 0) {
        const double bound = row.friction * std::max(lambda[r][0], 0.0);
        trial[r] = lambda[r].tail<2>() - row.rho * rate.tail<2>();
        const double length = trial[r].norm();
        if (bound == 0) {
          // Not pressed: no friction (and no term: the disk is a point).
        } else if (length <= bound) {
          f.tail<2>() = trial[r];
          flags |= 2;
          value += trial[r].squaredNorm() / (2 * row.rho);
        } else {
          f.tail<2>() = trial[r] * (bound / length);
          flags |= 4;
          value += (length * length - (length - bound) * (length - bound)) / (2 * row.rho);
        }
      }
      force[r] = f;
      state[r] = flags;
    }
    return value;
  };
  // d f / d rate of a row in its state (3 x 3; rows of a limit use the first entry).
  auto derivative = [&](size_t r) -> Eigen::Matrix3d {
    const Row& row = (*rows)[r];
    Eigen::Matrix3d d = Eigen::Matrix3d::Zero();
    if (state[r] & 1) d(0, 0) = row.rho;
    if (state[r] & 2) d.bottomRightCorner<2, 2>() = row.rho * Eigen::Matrix2d::Identity();
    if (state[r] & 4) {
      // On the rim: f_t = bound w / |w|, w = lambda_t - rho rate_t.
      const double bound = row.friction * std::max(lambda[r][0], 0.0), length = trial[r].norm();
      const Eigen::Vector2d u = trial[r] / length;
      d.bottomRightCorner<2, 2>() = (row.rho * bound / length) * (Eigen::Matrix2d::Identity() - u * u.transpose());
    }
    return d;
  };
  // The stiffness of a body's ground contacts on its twist.
  auto body_stiffness = [&](size_t i) {
    Eigen::Matrix<double, 6, 6> s = Eigen::Matrix<double, 6, 6>::Zero();
    for (int r : body_rows[i]) {
      if (state[r] != 0) s.noalias() += (*rows)[r].point.transpose() * derivative(r) * (*rows)[r].point;
    }
    return s;
  };
  Eigen::MatrixXd hessian(n, n);
  Eigen::VectorXd gradient(n), step(n), trial_point(n), wrench(6 * bodies), other_force(others);
  Products at_v, along, at_trial;
  Eigen::LLT<Eigen::MatrixXd, Eigen::Lower> factor(n);
  // What the factor holds: per body its rows' stiffness on its twist, per other row its d f / d rate.
  std::vector<Eigen::Matrix<double, 6, 6>> stiffness(bodies, Eigen::Matrix<double, 6, 6>::Zero());
  std::vector<Eigen::Matrix3d> row_derivative(count, Eigen::Matrix3d::Zero());
  const double scale = std::max(b.cwiseAbs().maxCoeff(), 1e-300);
  bool factored = false;
  std::vector<int> factored_state;
  double relaxation = 1.0, last_change = std::numeric_limits<double>::infinity();
  bool settled = count == 0;
  for (int pass = 0; pass < options_.max_passes; ++pass) {
    // Semismooth Newton with a backtracking line search on the objective.
    multiply(*v, &at_v);
    double value = evaluate(*v, at_v);
    for (int iteration = 0; iteration < 30; ++iteration) {
      // The gradient: J^T (W J v - wrench) + (diagonal) v + springs^T springs v - other^T f - b.
      for (size_t i = 0; i < bodies; ++i) {
        wrench.segment<6>(6 * i).noalias() = a.mass[i] * at_v.twist.segment<6>(6 * i);
      }
      other_force.setZero();
      for (size_t r = 0; r < count; ++r) {
        if ((*rows)[r].body >= 0) {
          wrench.segment<6>(6 * (*rows)[r].body).noalias() -= (*rows)[r].point.transpose() * force[r];
        } else {
          other_force.segment(offset[r], size[r]) = force[r].head(size[r]);
        }
      }
      gradient = a.diagonal.cwiseProduct(*v) - b;
      gradient.noalias() += jacobian_.transpose() * wrench;
      gradient.noalias() += a.springs.transpose() * at_v.springs;
      gradient.noalias() -= other.transpose() * other_force;
      ++totals_.newton;
      if (gradient.cwiseAbs().maxCoeff() <= 1e-13 * scale) break;
      // The Hessian changes only where a row changes state (and, slightly, with
      // a sliding row's direction): the factor of the same states serves again.
      const bool sliding = std::any_of(state.begin(), state.end(), [](int flags) { return flags & 4; });
      // Only the rows whose state changed since the last factor, and the bodies
      // they touch, are updated in it (its lower triangle, which the factor reads).
      if (!factored || state != factored_state) {
        std::vector<bool> changed(bodies, !factored);
        if (!factored) {
          // In full: J^T (W + S) J + (diagonal) + springs^T springs, S the
          // rows' stiffness on each body's twist: one rank update.
          factored_state = state;
          for (size_t i = 0; i < bodies; ++i) stiffness[i] = body_stiffness(i);
          Eigen::MatrixXd root(6 * bodies, n);
          for (size_t i = 0; i < bodies; ++i) {
            const Eigen::LLT<Eigen::Matrix<double, 6, 6>> weight(a.mass[i] + stiffness[i]);
            root.middleRows<6>(6 * i).noalias() = weight.matrixU() * jacobian_.middleRows<6>(6 * i);
          }
          hessian.setZero();
          hessian.selfadjointView<Eigen::Lower>().rankUpdate(root.transpose());
          hessian.selfadjointView<Eigen::Lower>().rankUpdate(a.springs.transpose());
          hessian.diagonal() += a.diagonal;
          for (size_t r = 0; r < count; ++r) {
            if (offset[r] < 0) continue;
            row_derivative[r] = derivative(r);
            if (state[r] == 0) continue;
            const auto j = other.middleRows(offset[r], size[r]);
            const Eigen::MatrixXd weighted = row_derivative[r].topLeftCorner(size[r], size[r]) * j;
            hessian.triangularView<Eigen::Lower>() += j.transpose() * weighted;
          }
          changed.assign(bodies, false);
        }
        for (size_t r = 0; r < count; ++r) {
          if (state[r] == factored_state[r]) continue;
          const Row& row = (*rows)[r];
          if (row.body >= 0) {
            changed[row.body] = true;
            continue;
          }
          const int k = size[r];
          const Eigen::Matrix3d d = derivative(r);
          const auto j = other.middleRows(offset[r], k);
          const Eigen::MatrixXd weighted = (d - row_derivative[r]).topLeftCorner(k, k) * j;
          hessian.triangularView<Eigen::Lower>() += j.transpose() * weighted;
          row_derivative[r] = d;
        }
        for (size_t i = 0; i < bodies; ++i) {
          if (!changed[i]) continue;
          const Eigen::Matrix<double, 6, 6> s = body_stiffness(i);
          const std::vector<int>& path = links_[link_of_body_[i]].path;
          const int first = path.front(), width = static_cast<int>(path.size());
          const auto j = jacobian_.middleRows<6>(6 * i).middleCols(first, width);
          const Eigen::Matrix<double, 6, Eigen::Dynamic> weighted = (s - stiffness[i]) * j;
          hessian.block(first, first, width, width).triangularView<Eigen::Lower>() += j.transpose().lazyProduct(weighted);
          stiffness[i] = s;
        }
        factor.compute(hessian);
        factored = true;
        factored_state = state;
      }
      step = factor.solve(-gradient);
      const std::vector<int> pattern = state;
      const double slope = gradient.dot(step);
      multiply(step, &along);
      double length = 1.0;
      for (;;) {
        trial_point = *v + length * step;
        at_trial.twist = at_v.twist + length * along.twist;
        at_trial.springs = at_v.springs + length * along.springs;
        at_trial.other = at_v.other + length * along.other;
        const double next = evaluate(trial_point, at_trial);
        if (next <= value + 1e-4 * length * slope || length < 1e-4) {
          value = next;
          break;
        }
        length *= 0.5;
      }
      v->swap(trial_point);
      std::swap(at_v, at_trial);
      // A full step that kept every row's state solved the (then linear) problem exactly.
      if (length == 1.0 && !sliding && state == pattern) break;
      if (length * step.cwiseAbs().maxCoeff() <= 1e-3 * options_.velocity_tolerance_m_s) break;
    }
    if (count == 0) break;
    // The multipliers take the rows' impulses; settled when none moves by
    // more than rho times the velocity tolerance.
    // Where a contact flips between sticking and sliding from pass to pass
    // (the friction bound follows the normal multiplier), the change grows
    // instead of shrinking: then the update is halved (measured on random
    // gaits: halving only on growth, not on slow shrinking, leaves 44% fewer
    // steps above the tolerance and takes 5% less time).
    double change = 0;
    for (size_t r = 0; r < count; ++r) {
      change = std::max(change, (force[r] - lambda[r]).cwiseAbs().maxCoeff() / (*rows)[r].rho);
    }
    if (change > last_change) relaxation = std::max(0.05, relaxation * 0.5);
    last_change = change;
    for (size_t r = 0; r < count; ++r) lambda[r] += relaxation * (force[r] - lambda[r]);
    ++totals_.passes;
    if (change <= options_.velocity_tolerance_m_s) {
      settled = true;
      break;
    }
  }
  if (!settled) ++totals_.unconverged;
  multipliers_.clear();
  for (size_t r = 0; r < count; ++r) multipliers_.push_back({(*rows)[r].key, lambda[r]});
  std::sort(multipliers_.begin(), multipliers_.end(),
            [](const std::pair<int, Eigen::Vector3d>& x, const std::pair<int, Eigen::Vector3d>& y) {
              return x.first < y.first;
            });
}

void RigidTree::Step() {
  const double h = options_.dt_s;
  const int n = static_cast<int>(velocity_.size());
  std::vector<Eigen::Vector3d> vel, ang, acc, ang_acc;
  BodyMotion(&vel, &ang, &acc, &ang_acc);
  // The step's quadratic form: the mass matrix J^T W J over every body's
  // twist J v (W its mass and inertia), and the forces at zero acceleration
  // (inertia and gravity).
  const int bodies = static_cast<int>(model_.bodies.size());
  Quadratic a;
  a.mass.resize(bodies);
  a.diagonal = Eigen::VectorXd::Zero(n);
  Eigen::VectorXd wrench(6 * bodies);
  const Eigen::Vector3d gravity(0, 0, -model_.gravity_m_s2);
  for (int i = 0; i < bodies; ++i) {
    const RobotBody& body = model_.bodies[i];
    const Eigen::Matrix3d r = pose_[i].linear();
    const Eigen::Matrix3d inertia = r * inertia_[i].asDiagonal() * r.transpose();
    a.mass[i].setZero();
    a.mass[i].topLeftCorner<3, 3>().diagonal().setConstant(body.mass_kg);
    a.mass[i].bottomRightCorner<3, 3>() = inertia;
    wrench.segment<3>(6 * i) = body.mass_kg * (acc[i] - gravity);
    wrench.segment<3>(6 * i + 3) = inertia * ang_acc[i] + ang[i].cross(inertia * ang[i]);
  }
  // b = M v - h (bias): J^T (W J v - h wrench).
  Eigen::VectorXd weighted = jacobian_ * velocity_;
  for (int i = 0; i < bodies; ++i) weighted.segment<6>(6 * i) = a.mass[i] * weighted.segment<6>(6 * i);
  Eigen::VectorXd b = jacobian_.transpose() * (weighted - h * wrench);
  // Joint springs and dampers, backward Euler on the joint coordinates.
  for (const Link& link : links_) {
    for (const Dof& dof : link.dofs) {
      const int i = dof.velocity;
      a.diagonal[i] += h * dof.damping + h * h * dof.stiffness;
      b[i] -= h * dof.stiffness * coordinates_[dof.coordinate];
    }
  }
  std::vector<Eigen::RowVectorXd> springs;
  // Actuators: the valve's pressure through its lag, exactly over the step
  // (switching where the valve switches), and the restoring spring while off.
  for (size_t i = 0; i < model_.actuators.size(); ++i) {
    const RobotActuator& actuator = model_.actuators[i];
    const double tau = actuator.rise_time_s;
    const double first = std::min(std::max(valve_switch_s_[i], 0.0), h);
    double integral = 0, off = 0;
    for (const auto& [duration, on] : {std::pair<double, bool>{first, valve_on_[i]}, {h - first, !valve_on_[i]}}) {
      if (!(duration > 0)) continue;
      const double target = on ? 1.0 : 0.0;
      if (tau > 0) {
        const double decay = std::exp(-duration / tau);
        integral += target * duration + (pressure_[i] - target) * tau * (1 - decay);
        pressure_[i] = target + (pressure_[i] - target) * decay;
      } else {
        integral += target * duration;
        pressure_[i] = target;
      }
      if (!on) off += duration;
    }
    if (first < h) valve_on_[i] = !valve_on_[i];
    valve_switch_s_[i] = std::numeric_limits<double>::infinity();
    Eigen::RowVectorXd j;
    const double length = ActuatorLengthAndJacobian(static_cast<int>(i), &j);
    b += (actuator.force_n * integral) * j.transpose();
    const double share = off / h;  // of the step the restoring spring acts
    if (share > 0) {
      const double k = share * actuator.spring_n_m, c = share * actuator.damping_n_s_m;
      springs.push_back(std::sqrt(h * h * k + h * c) * j);
      b -= (h * k * (length - actuator.min_length_m)) * j.transpose();
    }
  }
  a.springs.resize(springs.size(), n);
  for (size_t k = 0; k < springs.size(); ++k) a.springs.row(k) = springs[k];
  std::vector<Row> rows;
  BuildRows(vel, ang, &rows);
  Eigen::VectorXd v = velocity_;
  SolveRows(a, b, &rows, &v);
  velocity_ = v;
  // Positions from the new velocities.
  for (size_t k = 0, root = 0; k < links_.size(); ++k) {
    if (links_[k].parent >= 0) continue;
    Eigen::Isometry3d& pose = root_pose_[root++];
    const int r = links_[k].root_velocity;
    pose.translation() += h * velocity_.segment<3>(r);
    const Eigen::Vector3d turn = h * velocity_.segment<3>(r + 3);
    if (turn.norm() > 0) {
      Eigen::Quaterniond q(Eigen::AngleAxisd(turn.norm(), turn.normalized()) * Eigen::Quaterniond(pose.linear()));
      pose.linear() = q.normalized().toRotationMatrix();
    }
  }
  for (const Link& link : links_) {
    for (const Dof& dof : link.dofs) coordinates_[dof.coordinate] += h * velocity_[dof.velocity];
  }
  time_s_ += h;
  ++totals_.steps;
  Kinematics();
}

void RigidTree::SetBodyVelocity(int i, const Eigen::Vector3d& linear_m_s, const Eigen::Vector3d& angular_rad_s) {
  Eigen::VectorXd target = jacobian_ * velocity_;
  target.segment<6>(6 * i) << linear_m_s, angular_rad_s;
  const Eigen::MatrixXd normal = jacobian_.transpose() * jacobian_;
  velocity_ = normal.ldlt().solve(jacobian_.transpose() * target);
}

std::string RigidTree::CheckHealth(double max_speed_m_s) const {
  std::vector<Eigen::Vector3d> vel, ang, acc, ang_acc;
  BodyMotion(&vel, &ang, &acc, &ang_acc);
  for (size_t i = 0; i < model_.bodies.size(); ++i) {
    if (!pose_[i].matrix().allFinite() || !std::isfinite(vel[i].squaredNorm() + ang[i].squaredNorm())) {
      return "body '" + model_.bodies[i].name + "' has a non-finite state at t = " + FormatNumber(time_s_) + " s";
    }
    if (vel[i].norm() > max_speed_m_s) {
      return "body '" + model_.bodies[i].name + "' moves at " + FormatNumber(vel[i].norm()) + " m/s at t = " +
             FormatNumber(time_s_) + " s (limit " + FormatNumber(max_speed_m_s) + " m/s)";
    }
  }
  return "";
}

}  // namespace softlab
