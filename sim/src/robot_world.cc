#include "softlab/sim/robot_world.h"

#include <BulletDynamics/MLCPSolvers/btDantzigSolver.h>
#include <BulletDynamics/MLCPSolvers/btLemkeSolver.h>
#include <BulletDynamics/MLCPSolvers/btMLCPSolver.h>
#include <btBulletDynamicsCommon.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <vector>

#include "rigid_tree.h"
#include "softlab/core/error.h"
#include "softlab/core/io.h"

namespace softlab {
namespace {

btVector3 Bt(const Eigen::Vector3d& v) { return btVector3(v.x(), v.y(), v.z()); }
Eigen::Vector3d Eig(const btVector3& v) { return Eigen::Vector3d(v.x(), v.y(), v.z()); }

// The rotation whose columns are the joint axes x = axis, z = up, y = z x x.
btMatrix3x3 JointBasis(const Eigen::Vector3d& axis, const Eigen::Vector3d& up) {
  const Eigen::Vector3d y = up.cross(axis);
  return btMatrix3x3(axis.x(), y.x(), up.x(), axis.y(), y.y(), up.y(), axis.z(), y.z(), up.z());
}

// The kinds of constraint row a joint or actuator writes.
enum class RowKind {
  kHard,      // bilateral: C -> 0 with Baumgarte feedback
  kSoft,      // implicit spring-damper: impulse = h (k C + d dC/dt) at the end of the step
  kUpper,     // one-sided C <= 0 (a maximum); may close the gap in one step, no further
  kLower,     // one-sided C >= 0 (a minimum)
};

// Writes constraint rows in Bullet's convention: J v = rhs with J chosen so
// that J v = -dC/dt, and impulse lambda on body a = lambda * J_a.
class RowWriter {
 public:
  RowWriter(btTypedConstraint::btConstraintInfo2* info, const btRigidBody& a, const btRigidBody& b)
      : info_(info), a_(a), b_(b) {}

  // Row for C = (p_b - p_a) . dir between the points at `point_a` on body a
  // and `point_b` on body b (world). When dir turns with body a (a joint
  // axis), pass point_a = point_b: the lever arm p_b - x_a then accounts for
  // the turning of dir exactly. When dir is the line between the points (an
  // actuator), its turning does not change C to first order.
  void Linear(const btVector3& dir, const btVector3& point_a, const btVector3& point_b, double c, RowKind kind,
              double k = 0, double d = 0) {
    const btVector3 lever_a = point_a - a_.getCenterOfMassPosition();
    const btVector3 lever_b = point_b - b_.getCenterOfMassPosition();
    Write(dir, lever_a.cross(dir), -dir, -lever_b.cross(dir), c, kind, k, d);
  }

  // Row for C = rotation of b relative to a about `axis` (world).
  void Angular(const btVector3& axis, double c, RowKind kind, double k = 0, double d = 0) {
    Write(btVector3(0, 0, 0), axis, btVector3(0, 0, 0), -axis, c, kind, k, d);
  }

 private:
  void Write(const btVector3& j1_lin, const btVector3& j1_ang, const btVector3& j2_lin, const btVector3& j2_ang,
             double c, RowKind kind, double k, double d) {
    const int s = row_ * info_->rowskip;
    for (int i = 0; i < 3; ++i) {
      info_->m_J1linearAxis[s + i] = j1_lin[i];
      info_->m_J1angularAxis[s + i] = j1_ang[i];
      info_->m_J2linearAxis[s + i] = j2_lin[i];
      info_->m_J2angularAxis[s + i] = j2_ang[i];
    }
    const double fps = info_->fps, h = 1 / fps;
    double rhs = 0, cfm = 0, lo = -SIMD_INFINITY, hi = SIMD_INFINITY;
    switch (kind) {
      case RowKind::kHard:
        rhs = info_->erp * fps * c;
        break;
      case RowKind::kSoft: {
        // Backward Euler of f = -k C - d dC/dt: J v+ = k C / (h k + d) - lambda / (h (h k + d)).
        // Bullet scales cfm by the row's effective mass, so divide by D = J M^-1 J^T;
        // SolveRow then takes the exact step for this compliance.
        const double denominator = h * k + d;
        if (!(denominator > 0)) {
          lo = hi = 0;
          break;
        }
        const double inverse_mass = j1_lin.length2() * a_.getInvMass() +
                                    j1_ang.dot(a_.getInvInertiaTensorWorld() * j1_ang) +
                                    j2_lin.length2() * b_.getInvMass() +
                                    j2_ang.dot(b_.getInvInertiaTensorWorld() * j2_ang);
        rhs = k * c / denominator;
        cfm = 1 / (h * denominator) / inverse_mass;
        break;
      }
      case RowKind::kUpper:
        rhs = c > 0 ? info_->erp * fps * c : fps * c;
        lo = 0;
        break;
      case RowKind::kLower:
        rhs = c < 0 ? info_->erp * fps * c : fps * c;
        hi = 0;
        break;
    }
    info_->m_constraintError[s] = rhs;
    info_->cfm[s] = cfm;
    info_->m_lowerLimit[s] = lo;
    info_->m_upperLimit[s] = hi;
    ++row_;
  }

  btTypedConstraint::btConstraintInfo2* info_;
  const btRigidBody& a_;
  const btRigidBody& b_;
  int row_{0};
};

// One projected Gauss-Seidel update of a constraint row, replacing Bullet's
// generic one. Bullet's update, lambda += rhs - cfm lambda - D^-1 J dv, has the
// right fixed point for a compliant row but diverges once cfm > 1 (a soft
// spring on a light body). Dividing the step by 1 + cfm makes it the exact
// minimiser along the row for any compliance; rows with cfm = 0 (all of
// Bullet's own: joints' locks, friction) are solved exactly as before.
btScalar SolveRow(btSolverBody& a, btSolverBody& b, const btSolverConstraint& c) {
  btScalar delta = c.m_rhs - btScalar(c.m_appliedImpulse) * c.m_cfm;
  delta -= (c.m_contactNormal1.dot(a.internalGetDeltaLinearVelocity()) +
            c.m_relpos1CrossNormal.dot(a.internalGetDeltaAngularVelocity())) * c.m_jacDiagABInv;
  delta -= (c.m_contactNormal2.dot(b.internalGetDeltaLinearVelocity()) +
            c.m_relpos2CrossNormal.dot(b.internalGetDeltaAngularVelocity())) * c.m_jacDiagABInv;
  delta /= 1 + c.m_cfm;
  const btScalar sum = btScalar(c.m_appliedImpulse) + delta;
  if (sum < c.m_lowerLimit) {
    delta = c.m_lowerLimit - c.m_appliedImpulse;
    c.m_appliedImpulse = c.m_lowerLimit;
  } else if (sum > c.m_upperLimit) {
    delta = c.m_upperLimit - c.m_appliedImpulse;
    c.m_appliedImpulse = c.m_upperLimit;
  } else {
    c.m_appliedImpulse = sum;
  }
  a.internalApplyImpulse(c.m_contactNormal1 * a.internalGetInvMass(), c.m_angularComponentA, delta);
  b.internalApplyImpulse(c.m_contactNormal2 * b.internalGetInvMass(), c.m_angularComponentB, delta);
  return delta / c.m_jacDiagABInv;
}

}  // namespace

// Bullet's solver with two changes for joint rows: SolveRow (set right before
// the iterations, because Bullet resets its row functions whenever the
// solver mode changes), and warm starting. Bullet warm-starts contacts but
// starts every joint row from zero impulse, so a chain of stiff joints never
// converges in a few iterations and a robot at rest jitters; with friction,
// that jitter walks it across the floor. Each row here starts from its
// impulse of the previous step (clamped to its current limits).
class CompliantSolver : public btSequentialImpulseConstraintSolver {
 public:
  void convertJoints(btTypedConstraint** constraints, int num_constraints, const btContactSolverInfo& info) override {
    btSequentialImpulseConstraintSolver::convertJoints(constraints, num_constraints, info);
    ForEachJointRow([this](btSolverConstraint& row, std::vector<double>& previous, size_t k) {
      if (k >= previous.size()) return;
      const double impulse = std::min(std::max(previous[k], double(row.m_lowerLimit)), double(row.m_upperLimit));
      row.m_appliedImpulse = impulse;
      btSolverBody& a = m_tmpSolverBodyPool[row.m_solverBodyIdA];
      btSolverBody& b = m_tmpSolverBodyPool[row.m_solverBodyIdB];
      a.internalApplyImpulse(row.m_contactNormal1 * a.internalGetInvMass(), row.m_angularComponentA, impulse);
      b.internalApplyImpulse(row.m_contactNormal2 * b.internalGetInvMass(), row.m_angularComponentB, impulse);
    });
  }

  btScalar solveGroupCacheFriendlyIterations(btCollisionObject** bodies, int num_bodies,
                                             btPersistentManifold** manifolds, int num_manifolds,
                                             btTypedConstraint** constraints, int num_constraints,
                                             const btContactSolverInfo& info, btIDebugDraw* debug) override {
    setConstraintRowSolverGeneric(SolveRow);
    return btSequentialImpulseConstraintSolver::solveGroupCacheFriendlyIterations(
        bodies, num_bodies, manifolds, num_manifolds, constraints, num_constraints, info, debug);
  }

  btScalar solveGroupCacheFriendlyFinish(btCollisionObject** bodies, int num_bodies,
                                         const btContactSolverInfo& info) override {
    ForEachJointRow([](btSolverConstraint& row, std::vector<double>& previous, size_t k) {
      if (previous.size() <= k) previous.resize(k + 1);
      previous[k] = row.m_appliedImpulse;
    });
    return btSequentialImpulseConstraintSolver::solveGroupCacheFriendlyFinish(bodies, num_bodies, info);
  }

 private:
  // Calls f(row, impulses of its constraint, index of the row in its constraint).
  template <typename F>
  void ForEachJointRow(F f) {
    const void* owner = nullptr;
    size_t k = 0;
    std::vector<double>* previous = nullptr;
    for (int j = 0; j < m_tmpSolverNonContactConstraintPool.size(); ++j) {
      btSolverConstraint& row = m_tmpSolverNonContactConstraintPool[j];
      if (row.m_originalContactPoint != owner) {
        owner = row.m_originalContactPoint;
        previous = &impulses_[owner];
        k = 0;
      }
      f(row, *previous, k++);
    }
  }

  std::map<const void*, std::vector<double>> impulses_;  // per constraint, per row (N s or N m s)
};

namespace {

// Limits closer than this get a constraint row this step: more than any
// joint or actuator travels in one step (2 mm at 4 m/s and 0.5 ms).
constexpr double kLimitReach = 2e-3;  // m

// Rotation vector of q (shortest way round), in q's own axes.
btVector3 RotationVector(btQuaternion q) {
  if (q.w() < 0) q = -q;
  const btVector3 v(q.x(), q.y(), q.z());
  const double s = v.length();
  if (s < 1e-12) return 2 * v;
  return v * (2 * std::atan2(s, q.w()) / s);
}

// One RobotJoint: frames on both bodies that coincide at rest.
class JointConstraint : public btTypedConstraint {
 public:
  JointConstraint(btRigidBody& a, btRigidBody& b, const RobotJoint& joint)
      : btTypedConstraint(MAX_CONSTRAINT_TYPE, a, b), joint_(joint) {
    const btTransform world(JointBasis(joint.axis, joint.up), Bt(joint.anchor_m));
    frame_a_ = a.getCenterOfMassTransform().inverse() * world;
    frame_b_ = b.getCenterOfMassTransform().inverse() * world;
  }

  // Limit rows are written only near a limit (within kLimitReach) and after
  // the fixed rows, so the warm start of the fixed rows stays aligned.
  void getInfo1(btConstraintInfo1* info) override {
    upper_ = lower_ = false;
    if (joint_.type == JointType::kPrismaticSpherical) {
      const double extension = Extension();
      upper_ = extension > joint_.max_extension_m - kLimitReach;
      lower_ = extension < joint_.min_extension_m + kLimitReach;
    }
    info->m_numConstraintRows = 6 + (upper_ ? 1 : 0) + (lower_ ? 1 : 0);
    info->nub = 0;
  }

  void getInfo2(btConstraintInfo2* info) override {
    const btTransform wa = m_rbA.getCenterOfMassTransform() * frame_a_;
    const btTransform wb = m_rbB.getCenterOfMassTransform() * frame_b_;
    const btMatrix3x3& basis = wa.getBasis();
    const btVector3 axes[3] = {basis.getColumn(0), basis.getColumn(1), basis.getColumn(2)};
    const btVector3 d = wb.getOrigin() - wa.getOrigin();
    const btVector3 rotation = RotationVector(wa.getRotation().inverse() * wb.getRotation());
    const JointSpring& s = joint_.spring;
    RowWriter rows(info, m_rbA, m_rbB);

    // Translations: locked, except the prismatic axis (spring, then travel limits at the end).
    const btVector3 pb = wb.getOrigin();
    for (int i = 0; i < 3; ++i) {
      const double c = d.dot(axes[i]);
      if (i == 0 && joint_.type == JointType::kPrismaticSpherical) {
        rows.Linear(axes[0], pb, pb, c, RowKind::kSoft, s.linear_n_m, s.linear_damping_n_s_m);
      } else {
        rows.Linear(axes[i], pb, pb, c, RowKind::kHard);
      }
    }
    // Rotations: twist about x, bending about y and z.
    const double k[3] = {s.twist_n_m_rad, s.bend_n_m_rad[0], s.bend_n_m_rad[1]};
    const double c[3] = {s.twist_damping_n_m_s_rad, s.bend_damping_n_m_s_rad[0], s.bend_damping_n_m_s_rad[1]};
    for (int i = 0; i < 3; ++i) {
      const bool locked = joint_.type == JointType::kFixed || (joint_.type == JointType::kHinge && i > 0);
      rows.Angular(axes[i], rotation[i], locked ? RowKind::kHard : RowKind::kSoft, k[i], c[i]);
    }
    const double extension = d.dot(axes[0]);
    if (upper_) rows.Linear(axes[0], pb, pb, extension - joint_.max_extension_m, RowKind::kUpper);
    if (lower_) rows.Linear(axes[0], pb, pb, extension - joint_.min_extension_m, RowKind::kLower);
  }

  void setParam(int, btScalar, int) override {}
  btScalar getParam(int, int) const override { return 0; }

  double Extension() const {
    const btTransform wa = m_rbA.getCenterOfMassTransform() * frame_a_;
    const btTransform wb = m_rbB.getCenterOfMassTransform() * frame_b_;
    return (wb.getOrigin() - wa.getOrigin()).dot(wa.getBasis().getColumn(0));
  }

  // How far the pivots are apart beyond what the joint allows (m).
  double Separation() const {
    const btTransform wa = m_rbA.getCenterOfMassTransform() * frame_a_;
    const btTransform wb = m_rbB.getCenterOfMassTransform() * frame_b_;
    btVector3 d = wb.getOrigin() - wa.getOrigin();
    if (joint_.type != JointType::kPrismaticSpherical) return d.length();
    const btVector3 axis = wa.getBasis().getColumn(0);
    const double along = d.dot(axis);
    d -= along * axis;
    const double beyond = std::max({0.0, along - joint_.max_extension_m, joint_.min_extension_m - along});
    return std::sqrt(d.length2() + beyond * beyond);
  }

  Eigen::Vector3d Rotation() const {
    const btQuaternion qa = (m_rbA.getCenterOfMassTransform() * frame_a_).getRotation();
    const btQuaternion qb = (m_rbB.getCenterOfMassTransform() * frame_b_).getRotation();
    return Eig(RotationVector(qa.inverse() * qb));
  }

 private:
  const RobotJoint& joint_;
  btTransform frame_a_;
  btTransform frame_b_;
  bool upper_{false};
  bool lower_{false};
};

// One RobotActuator: limits on its length and, when off, the restoring spring.
// The constant force when on is applied by RobotWorld::Step.
class ActuatorConstraint : public btTypedConstraint {
 public:
  ActuatorConstraint(btRigidBody& a, btRigidBody& b, const RobotActuator& actuator)
      : btTypedConstraint(MAX_CONSTRAINT_TYPE, a, b), actuator_(actuator) {
    point_a_ = a.getCenterOfMassTransform().inverse() * Bt(actuator.point_a_m);
    point_b_ = b.getCenterOfMassTransform().inverse() * Bt(actuator.point_b_m);
  }

  // The spring row (off only), then the length limits near them.
  void getInfo1(btConstraintInfo1* info) override {
    const double length = Length();
    upper_ = length > actuator_.max_length_m - kLimitReach;
    lower_ = length < actuator_.min_length_m + kLimitReach;
    info->m_numConstraintRows = (on_ ? 0 : 1) + (upper_ ? 1 : 0) + (lower_ ? 1 : 0);
    info->nub = 0;
  }

  void getInfo2(btConstraintInfo2* info) override {
    const btVector3 pa = PointA(), pb = PointB();
    const btVector3 n = Direction();
    const double length = (pb - pa).length();
    RowWriter rows(info, m_rbA, m_rbB);
    if (!on_) {
      rows.Linear(n, pa, pb, length - actuator_.min_length_m, RowKind::kSoft, actuator_.spring_n_m,
                  actuator_.damping_n_s_m);
    }
    if (upper_) rows.Linear(n, pa, pb, length - actuator_.max_length_m, RowKind::kUpper);
    if (lower_) rows.Linear(n, pa, pb, length - actuator_.min_length_m, RowKind::kLower);
  }

  void setParam(int, btScalar, int) override {}
  btScalar getParam(int, int) const override { return 0; }

  void set_on(bool on) { on_ = on; }
  btVector3 PointA() const { return m_rbA.getCenterOfMassTransform() * point_a_; }
  btVector3 PointB() const { return m_rbB.getCenterOfMassTransform() * point_b_; }
  btVector3 Direction() const {
    const btVector3 d = PointB() - PointA();
    return d.length() > 1e-12 ? d / d.length() : btVector3(1, 0, 0);
  }
  double Length() const { return (PointB() - PointA()).length(); }

  // Pushes the two points apart with `fraction` of the actuator's force.
  void ApplyForce(double fraction) {
    const btVector3 f = fraction * actuator_.force_n * Direction();
    m_rbA.applyForce(-f, PointA() - m_rbA.getCenterOfMassPosition());
    m_rbB.applyForce(f, PointB() - m_rbB.getCenterOfMassPosition());
  }

 private:
  const RobotActuator& actuator_;
  btVector3 point_a_;
  btVector3 point_b_;
  bool on_{false};
  bool upper_{false};
  bool lower_{false};
};

}  // namespace

struct RobotWorld::Impl {
  Impl(const RobotModel& model, const RobotWorldSettings& settings) : model_(model), settings_(settings) {}
  const RobotModel& model_;
  RobotWorldSettings settings_;
  double time_s_{0.0};
  btDefaultCollisionConfiguration config_;
  btCollisionDispatcher dispatcher_{&config_};
  btDbvtBroadphase broadphase_;
  std::unique_ptr<btMLCPSolverInterface> pivoting_;  // the direct solvers' LCP method
  std::unique_ptr<btSequentialImpulseConstraintSolver> solver_;
  std::unique_ptr<btDiscreteDynamicsWorld> world_;
  std::unique_ptr<btStaticPlaneShape> ground_shape_;
  std::unique_ptr<btRigidBody> ground_;
  std::vector<std::unique_ptr<btCollisionShape>> shapes_;
  std::vector<std::unique_ptr<btRigidBody>> bodies_;
  std::vector<std::unique_ptr<btTypedConstraint>> joints_;
  std::vector<std::unique_ptr<btTypedConstraint>> actuators_;
  std::vector<bool> actuator_on_;
  std::vector<double> pressure_;           // fraction of full force, per actuator
  std::vector<btVector3> marker_local_;    // marker offsets in their body's frame
};

const char* RobotEngineName(RobotEngine engine) {
  return engine == RobotEngine::kSoftlabRigid ? "softlab-rigid" : "bullet";
}

RobotEngine ParseRobotEngine(const std::string& name) {
  if (name == "bullet") return RobotEngine::kBullet;
  if (name == "softlab-rigid") return RobotEngine::kSoftlabRigid;
  throw InputError("unknown lumped-robot model '" + name + "' (expected softlab-rigid or bullet)");
}

RobotWorld::RobotWorld(const RobotModel& model, const RobotWorldSettings& settings) {
  if (settings.engine == RobotEngine::kSoftlabRigid) {
    RigidTreeOptions options;
    options.dt_s = settings.dt_s;
    tree_ = std::make_unique<RigidTree>(model, options);
    return;
  }
  impl_ = std::make_unique<Impl>(model, settings);
  switch (settings.bullet_solver) {
    case BulletSolver::kSequentialImpulse:
      impl_->solver_ = std::make_unique<CompliantSolver>();
      break;
    case BulletSolver::kDantzig:
      impl_->pivoting_ = std::make_unique<btDantzigSolver>();
      impl_->solver_ = std::make_unique<btMLCPSolver>(impl_->pivoting_.get());
      break;
    case BulletSolver::kLemke:
      impl_->pivoting_ = std::make_unique<btLemkeSolver>();
      impl_->solver_ = std::make_unique<btMLCPSolver>(impl_->pivoting_.get());
      break;
  }
  impl_->world_ = std::make_unique<btDiscreteDynamicsWorld>(&impl_->dispatcher_, &impl_->broadphase_, impl_->solver_.get(), &impl_->config_);
  impl_->world_->setGravity(btVector3(0, 0, -model.gravity_m_s2));
  btContactSolverInfo& info = impl_->world_->getSolverInfo();
  info.m_numIterations = settings.solver_iterations;
  info.m_timeStep = settings.dt_s;
  // Friction anchors (below) pull a sticking contact fully back to where it
  // stuck each step; Bullet's default of 0.2 lets the robot creep under a
  // steady actuation at steps of 1 ms and more.
  info.m_frictionERP = 1.0;

  // Ground: the plane z = 0. Bullet multiplies the two objects' friction and
  // restitution coefficients, so the ground carries 1 and each body the robot's value.
  impl_->ground_shape_ = std::make_unique<btStaticPlaneShape>(btVector3(0, 0, 1), 0);
  impl_->ground_ = std::make_unique<btRigidBody>(0.0, nullptr, impl_->ground_shape_.get());
  impl_->ground_->setFriction(1.0);
  impl_->ground_->setRestitution(1.0);
  // Bullet puts contact springs in series and adds dampers: the ground is
  // made rigid and undamped so each contact gets the robot's values.
  const bool compliant = model.ground.contact_stiffness_n_m > 0;
  if (compliant) impl_->ground_->setContactStiffnessAndDamping(1e12, 0.0);
  impl_->world_->addRigidBody(impl_->ground_.get());

  for (const RobotBody& body : model.bodies) {
    // Inertia of the solid box; contact through spheres at the box's eight
    // corners (each touching the box's faces): a point contact per corner
    // is smooth where a box face on the floor flips between contact patches.
    auto box = std::make_unique<btBoxShape>(Bt(body.size_m / 2));
    box->setMargin(std::min(5e-4, body.size_m.minCoeff() / 10));
    btVector3 inertia;
    box->calculateLocalInertia(body.mass_kg, inertia);
    const CornerSpheres corners = BodyCornerSpheres(body);
    auto sphere = std::make_unique<btSphereShape>(corners.radius_m);
    auto compound = std::make_unique<btCompoundShape>(false, 8);
    for (const Eigen::Vector3d& center : corners.centers_m) {
      compound->addChildShape(btTransform(btQuaternion::getIdentity(), Bt(center)), sphere.get());
    }
    btRigidBody::btRigidBodyConstructionInfo construction(body.mass_kg, nullptr, compound.get(), inertia);
    construction.m_startWorldTransform = btTransform(btQuaternion::getIdentity(), Bt(body.center_m));
    construction.m_friction = model.ground.friction;
    construction.m_restitution = model.ground.restitution;
    auto rigid = std::make_unique<btRigidBody>(construction);
    rigid->setActivationState(DISABLE_DEACTIVATION);
    // Friction anchors: a sticking contact keeps its first point, so static
    // friction holds a body in place instead of letting solver residuals
    // walk it across the floor.
    rigid->setCollisionFlags(rigid->getCollisionFlags() | btCollisionObject::CF_HAS_FRICTION_ANCHOR);
    if (compliant) {
      rigid->setContactStiffnessAndDamping(model.ground.contact_stiffness_n_m, model.ground.contact_damping_n_s_m);
    }
    impl_->world_->addRigidBody(rigid.get());
    impl_->shapes_.push_back(std::move(box));
    impl_->shapes_.push_back(std::move(sphere));
    impl_->shapes_.push_back(std::move(compound));
    impl_->bodies_.push_back(std::move(rigid));
  }
  // Joined bodies do not collide with each other (the paper lets adjacent
  // segments interpenetrate); all other pairs do.
  for (const RobotJoint& joint : model.joints) {
    impl_->joints_.push_back(std::make_unique<JointConstraint>(*impl_->bodies_[joint.body_a], *impl_->bodies_[joint.body_b], joint));
    impl_->world_->addConstraint(impl_->joints_.back().get(), true);
  }
  for (const RobotActuator& actuator : model.actuators) {
    impl_->actuators_.push_back(
        std::make_unique<ActuatorConstraint>(*impl_->bodies_[actuator.body_a], *impl_->bodies_[actuator.body_b], actuator));
    impl_->world_->addConstraint(impl_->actuators_.back().get(), true);
  }
  impl_->actuator_on_.assign(model.actuators.size(), false);
  impl_->pressure_.assign(model.actuators.size(), 0.0);
  for (const RobotMarker& marker : model.markers) {
    impl_->marker_local_.push_back(impl_->bodies_[marker.body]->getCenterOfMassTransform().inverse() * Bt(marker.position_m));
  }
}

RobotWorld::~RobotWorld() {
  if (!impl_) return;
  for (auto& c : impl_->actuators_) impl_->world_->removeConstraint(c.get());
  for (auto& c : impl_->joints_) impl_->world_->removeConstraint(c.get());
  for (auto& b : impl_->bodies_) impl_->world_->removeRigidBody(b.get());
  impl_->world_->removeRigidBody(impl_->ground_.get());
}

double RobotWorld::time_s() const { return tree_ ? tree_->time_s() : impl_->time_s_; }

void RobotWorld::SetActuator(int i, bool on, double switch_after_s) {
  if (tree_) return tree_->SetActuator(i, on, switch_after_s);
  impl_->actuator_on_[i] = on;
  static_cast<ActuatorConstraint*>(impl_->actuators_[i].get())->set_on(on);
}

void RobotWorld::Step() {
  if (tree_) return tree_->Step();
  // Pressure follows the valve with the actuator's lag (exact for a step of dt).
  for (size_t i = 0; i < impl_->actuators_.size(); ++i) {
    const double tau = impl_->model_.actuators[i].rise_time_s;
    const double target = impl_->actuator_on_[i] ? 1.0 : 0.0;
    impl_->pressure_[i] = tau > 0 ? target + (impl_->pressure_[i] - target) * std::exp(-impl_->settings_.dt_s / tau) : target;
    if (impl_->pressure_[i] > 0) static_cast<ActuatorConstraint*>(impl_->actuators_[i].get())->ApplyForce(impl_->pressure_[i]);
  }
  impl_->world_->stepSimulation(impl_->settings_.dt_s, 0, impl_->settings_.dt_s);
  impl_->time_s_ += impl_->settings_.dt_s;
}

Eigen::Vector3d RobotWorld::CenterOfMass() const {
  if (tree_) return tree_->CenterOfMass();
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  double mass = 0;
  for (size_t i = 0; i < impl_->bodies_.size(); ++i) {
    sum += impl_->model_.bodies[i].mass_kg * Eig(impl_->bodies_[i]->getCenterOfMassPosition());
    mass += impl_->model_.bodies[i].mass_kg;
  }
  return sum / mass;
}

Eigen::Vector3d RobotWorld::MarkerPosition(int i) const {
  if (tree_) return tree_->MarkerPosition(i);
  return Eig(impl_->bodies_[impl_->model_.markers[i].body]->getCenterOfMassTransform() * impl_->marker_local_[i]);
}

Eigen::Vector3d RobotWorld::BodyPosition(int i) const {
  return tree_ ? tree_->BodyPosition(i) : Eig(impl_->bodies_[i]->getCenterOfMassPosition());
}

Eigen::Quaterniond RobotWorld::BodyRotation(int i) const {
  if (tree_) return tree_->BodyRotation(i);
  const btQuaternion q = impl_->bodies_[i]->getOrientation();
  return Eigen::Quaterniond(q.w(), q.x(), q.y(), q.z());
}

double RobotWorld::ActuatorLength(int i) const {
  if (tree_) return tree_->ActuatorLength(i);
  return static_cast<const ActuatorConstraint*>(impl_->actuators_[i].get())->Length();
}

double RobotWorld::JointExtension(int i) const {
  if (tree_) return tree_->JointExtension(i);
  return static_cast<const JointConstraint*>(impl_->joints_[i].get())->Extension();
}

Eigen::Vector3d RobotWorld::JointRotation(int i) const {
  if (tree_) return tree_->JointRotation(i);
  return static_cast<const JointConstraint*>(impl_->joints_[i].get())->Rotation();
}

void RobotWorld::SetBodyVelocity(int i, const Eigen::Vector3d& linear_m_s, const Eigen::Vector3d& angular_rad_s) {
  if (tree_) return tree_->SetBodyVelocity(i, linear_m_s, angular_rad_s);
  impl_->bodies_[i]->setLinearVelocity(Bt(linear_m_s));
  impl_->bodies_[i]->setAngularVelocity(Bt(angular_rad_s));
}

std::string RobotWorld::CheckHealth(double max_speed_m_s, double max_joint_error_m) const {
  if (tree_) return tree_->CheckHealth(max_speed_m_s);  // its joints hold by construction
  for (size_t i = 0; i < impl_->bodies_.size(); ++i) {
    const btVector3 x = impl_->bodies_[i]->getCenterOfMassPosition();
    const btVector3 v = impl_->bodies_[i]->getLinearVelocity();
    const btVector3 w = impl_->bodies_[i]->getAngularVelocity();
    if (!std::isfinite(x.length2() + v.length2() + w.length2())) {
      return "body '" + impl_->model_.bodies[i].name + "' has a non-finite state at t = " + FormatNumber(impl_->time_s_) + " s";
    }
    if (v.length() > max_speed_m_s) {
      return "body '" + impl_->model_.bodies[i].name + "' moves at " + FormatNumber(v.length()) + " m/s at t = " +
             FormatNumber(impl_->time_s_) + " s (limit " + FormatNumber(max_speed_m_s) + " m/s)";
    }
  }
  for (size_t i = 0; i < impl_->joints_.size(); ++i) {
    const double separation = static_cast<const JointConstraint*>(impl_->joints_[i].get())->Separation();
    if (!(separation <= max_joint_error_m)) {
      return "joint '" + impl_->model_.joints[i].name + "' is pulled apart by " + FormatNumber(separation) + " m at t = " +
             FormatNumber(impl_->time_s_) + " s (limit " + FormatNumber(max_joint_error_m) + " m)";
    }
  }
  return "";
}

std::string RobotWorld::SolverSummary() const {
  if (!tree_) return "";
  const RigidTreeTotals& t = tree_->totals();
  const double steps = std::max<long>(t.steps, 1);
  char text[200];
  std::snprintf(text, sizeof(text), "%ld steps, %.2f multiplier passes and %.2f Newton iterations a step, %ld left "
                "above the tolerance", t.steps, t.passes / steps, t.newton / steps, t.unconverged);
  return text;
}

}  // namespace softlab
