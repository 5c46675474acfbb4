#include "softlab/sim/soft_world.h"

#include <cmath>
#include <numeric>
#include <sstream>

#include "bullet_world.h"
#include "softlab/core/error.h"
#include "softlab/core/io.h"

namespace softlab {

const char* SoftBodyKindName(SoftBodyKind kind) {
  switch (kind) {
    case SoftBodyKind::kPbd: return "pbd";
    case SoftBodyKind::kFem: return "fem";
    case SoftBodyKind::kSoftlabFem: return "softlab-fem";
    case SoftBodyKind::kReduced: return "reduced";
  }
  return "?";
}

SoftBodyKind ParseSoftBodyKind(const std::string& name) {
  if (name == "pbd") return SoftBodyKind::kPbd;
  if (name == "fem") return SoftBodyKind::kFem;
  if (name == "softlab-fem") return SoftBodyKind::kSoftlabFem;
  if (name == "reduced") return SoftBodyKind::kReduced;
  throw InputError("unknown soft-body model '" + name + "' (expected softlab-fem, fem, pbd or reduced)");
}

bool SoftSimOptions::IsValid(std::string* error) const {
  std::ostringstream why;
  if (!(dt_s >= 0) || !std::isfinite(dt_s)) {
    why << "the step must be positive, or 0 for the default (got " << dt_s << " s)";
  } else if (pbd_iterations < 0) {
    why << "pbd iterations must be positive, or 0 for the material's (got " << pbd_iterations << ")";
  } else if (!(fem_tolerance > 0 && fem_tolerance < 1) || fem_iterations < 1) {
    why << "FEM tolerance must be in (0, 1) and iterations positive (got " << fem_tolerance << ", "
        << fem_iterations << ")";
  } else if (!(softlab_fem_tolerance > 0 && softlab_fem_tolerance < 1)) {
    why << "softlab-fem tolerance must be in (0, 1) (got " << softlab_fem_tolerance << ")";
  } else if (!(max_speed_m_s > 0)) {
    why << "blow-up speed must be positive (got " << max_speed_m_s << " m/s)";
  }
  if (error != nullptr) *error = why.str();
  return why.str().empty();
}

double SoftStep(const SoftRobotModel& model, const SoftSimOptions& options) {
  if (options.dt_s > 0) return options.dt_s;
  if (options.body == SoftBodyKind::kFem) return 1e-3;
  if (options.body == SoftBodyKind::kSoftlabFem) return 1e-2;
  if (options.body == SoftBodyKind::kReduced) return options.reduced ? options.reduced->full->options.dt_s : 1e-2;
  return model.material.has_pbd ? model.material.pbd_dt_s : 0.0;
}

std::shared_ptr<const FemBodyModel> SoftFemBodyModel(const SoftRobotModel& model, double dt_s, double tolerance) {
  FemBodyOptions fem;
  fem.dt_s = dt_s;
  fem.gravity_m_s2 = Eigen::Vector3d(0, 0, -9.80665);
  fem.ground = true;
  fem.friction = model.friction;
  fem.tolerance = tolerance;
  const RobotMaterial& bulk = model.material.bulk;
  const FemMaterial material{bulk.youngs_modulus_pa, bulk.poisson_ratio, bulk.damping_s};
  return MakeFemBodyModel(model.mesh, model.node_mass_kg, {}, material, fem);
}

namespace {

// The SMA wires (FemTendon, the law softlab-fem solves) as a Bullet force:
// evaluated where Bullet evaluates its elastic forces (the nodes' m_q), with
// the wire's stiffness as its force differential (k u u^T on the pull's rise,
// T / L (I - u u^T) across), so Bullet's implicit step takes the wires
// implicitly, as it takes the material (taken at the step's start, a wire of
// ~1e4 N/m on a few grams chatters between slack and its limit at 1 ms).
// Bullet's step is one Newton iteration from an explicit predictor: it
// resolves a wire whose pull rises over half its contraction (sma.ramp 0.5),
// not the bundled 5%, where the predictor carries the anchors past the
// wire's rest length and the slack wire cannot pull them back.
class WireForce : public btDeformableLagrangianForce {
 public:
  explicit WireForce(const std::vector<FemTendon>* wires) : wires_(wires) {}

  void addScaledForces(btScalar scale, TVStack& force) override { addScaledExplicitForce(scale, force); }
  void addScaledExplicitForce(btScalar scale, TVStack& force) override {
    ForEachWire([&](const FemTendon& w, const btVector3& u, double length) {
      const btVector3 f = scale * w.Tension(length) * u;
      Spread(w, f, &force);
    });
  }
  void addScaledElasticForceDifferential(btScalar scale, const TVStack& dx, TVStack& df) override {
    ForEachWire([&](const FemTendon& w, const btVector3& u, double length) {
      const double t = w.Tension(length);
      if (!(t > 0)) return;
      const btVector3 dd = Centroid(w.nodes_b, w.weights_b, dx) - Centroid(w.nodes_a, w.weights_a, dx);
      const double along = u.dot(dd);
      const double rise = t < w.max_tension_n ? w.stiffness_n_m : 0.0;
      Spread(w, scale * (rise * along * u + t / length * (dd - along * u)), &df);
    });
  }
  void addScaledDampingForce(btScalar, TVStack&) override {}
  void addScaledDampingForceDifferential(btScalar, const TVStack&, TVStack&) override {}
  void buildDampingForceDifferentialDiagonal(btScalar, TVStack&) override {}
  // Not gravity and not picking: Bullet treats this type as a plain force.
  btDeformableLagrangianForceType getForceType() override { return BT_MASSSPRING_FORCE; }

 private:
  // f on side a (towards b), -f on side b, by the anchors' weights.
  void Spread(const FemTendon& w, const btVector3& f, TVStack* out) const {
    const btSoftBody* body = m_softBodies[0];
    for (size_t k = 0; k < w.nodes_a.size(); ++k) (*out)[body->m_nodes[w.nodes_a[k]].index] += w.weights_a[k] * f;
    for (size_t k = 0; k < w.nodes_b.size(); ++k) (*out)[body->m_nodes[w.nodes_b[k]].index] -= w.weights_b[k] * f;
  }
  // The weighted sum of value(node) over an anchor's nodes.
  template <typename Value>
  static btVector3 Centroid(const std::vector<int>& nodes, const std::vector<double>& weights, Value value) {
    btVector3 c(0, 0, 0);
    for (size_t k = 0; k < nodes.size(); ++k) c += weights[k] * value(nodes[k]);
    return c;
  }
  btVector3 Centroid(const std::vector<int>& nodes, const std::vector<double>& weights, const TVStack& v) const {
    const btSoftBody* body = m_softBodies[0];
    return Centroid(nodes, weights, [&](int n) { return v[body->m_nodes[n].index]; });
  }
  // Calls visit(wire, u, length) with u the unit vector from a to b at m_q.
  template <typename Visit>
  void ForEachWire(Visit visit) const {
    if (m_softBodies.size() == 0) return;
    const btSoftBody* body = m_softBodies[0];
    for (const FemTendon& w : *wires_) {
      const auto q = [&](int n) { return body->m_nodes[n].m_q; };
      const btVector3 a = Centroid(w.nodes_a, w.weights_a, q), b = Centroid(w.nodes_b, w.weights_b, q);
      const double length = (b - a).norm();
      if (length > 0) visit(w, (b - a) / length, length);
    }
  }

  const std::vector<FemTendon>* wires_;
};

Eigen::Vector3d ToEigen(const btVector3& v) { return {v.x(), v.y(), v.z()}; }

}  // namespace

struct SoftRobotWorld::Impl {
  const SoftRobotModel& model;
  SoftSimOptions options;
  double dt_s{0.0};
  long steps{0};
  std::unique_ptr<PositionBasedWorld> pbd;
  std::unique_ptr<DeformableWorld> fem;
  bool fem_wires{false};  // Bullet's FEM body takes the wires as a WireForce
  btSoftBody* body{nullptr};               // the Bullet bodies'
  std::unique_ptr<FemBody> own;            // softlab-fem
  std::unique_ptr<ReducedBody> reduced;    // reduced

  Eigen::Vector3d X(int n) const {
    if (own) return own->Position(n);
    if (reduced) return reduced->Position(n);
    return ToEigen(body->m_nodes[n].m_x);
  }
  Eigen::Vector3d V(int n) const {
    if (own) return own->Velocity(n);
    if (reduced) return reduced->Velocity(n);
    return ToEigen(body->m_nodes[n].m_v);
  }
  std::vector<bool> on;
  std::vector<double> heat;
  std::vector<double> tension;
  std::vector<btVector3> before;            // #V, positions at the start of the step

  // The FEM body's ground z = 0, after each step, by projection with Coulomb friction:
  // a node below it is lifted onto it by its depth d; its sideways motion
  // over the step is undone if shorter than mu d (sticking), else shortened
  // by mu d (sliding); its velocity becomes the corrected step over dt.
  void ContactGround() {
    const double mu = model.friction;
    for (int n = 0; n < body->m_nodes.size(); ++n) {
      btSoftBody::Node& node = body->m_nodes[n];
      if (!(node.m_x.z() < 0)) continue;
      const double depth = -node.m_x.z();
      btVector3 x(node.m_x.x(), node.m_x.y(), 0.0);
      const btVector3 slide(x.x() - before[n].x(), x.y() - before[n].y(), 0.0);
      const double length = slide.length();
      if (length <= mu * depth) {
        x.setX(before[n].x());
        x.setY(before[n].y());
      } else {
        x -= slide * (mu * depth / length);
      }
      node.m_x = x;
      node.m_q = x;
      node.m_v = (x - before[n]) / dt_s;
      node.m_vn = node.m_v;  // Bullet's FEM step starts from m_vn
    }
  }

  // The position-based body's solve, in place of Bullet's: `iterations`
  // passes of Bullet's own link projection, each followed by the ground
  // (a node below z = 0 is lifted onto it by d, and its sideways motion
  // since the step began is shortened by up to mu d, so a node pressed
  // hard enough sticks), then velocities from the step as Bullet takes them,
  // (x - x0) (1 - kDP) / dt. Contact inside the loop lets the links feel
  // the ground; projected after it, a resting body sags by 1.2 mm (measured).
  int iterations{0};
  void SolvePositions() {
    const double mu = model.friction;
    for (int it = 0; it < iterations; ++it) {
      btSoftBody::PSolve_Links(body, 1.0, it / static_cast<double>(iterations));
      for (int n = 0; n < body->m_nodes.size(); ++n) {
        btSoftBody::Node& node = body->m_nodes[n];
        if (!(node.m_x.z() < 0)) continue;
        const double depth = -node.m_x.z();
        node.m_x.setZ(0.0);
        const btVector3 slide(node.m_x.x() - before[n].x(), node.m_x.y() - before[n].y(), 0.0);
        const double length = slide.length();
        node.m_x -= length <= mu * depth ? slide : slide * (mu * depth / length);
      }
    }
    const double keep = (1.0 - model.material.pbd_damping) / dt_s;
    for (int n = 0; n < body->m_nodes.size(); ++n) {
      body->m_nodes[n].m_v = (body->m_nodes[n].m_x - before[n]) * keep;
    }
  }

  Impl(const SoftRobotModel& m, const SoftSimOptions& o) : model(m), options(o) {}

  // An embedded point of the body now.
  Eigen::Vector3d At(const Embedding& e) const {
    return e.Evaluate([&](int n) { return X(n); });
  }

  // Heat lags, then each hot wire: a spring whose pull rises to max_force_n
  // x h over sma.ramp of its contraction past its heated rest length,
  // spread over its ends by their shape-function weights. Both FEM bodies take the wires into
  // their implicit steps: softlab-fem as tendons, Bullet's as a WireForce.
  std::vector<FemTendon> tendons;  // this step's wires, FEM bodies
  void HeatAndPull() {
    const SmaParameters& p = model.sma;
    for (size_t i = 0; i < model.muscles.size(); ++i) {
      const double tau = on[i] ? p.heating_s : p.cooling_s;
      const double target = on[i] ? 1.0 : 0.0;
      heat[i] = tau > 0 ? target + (heat[i] - target) * std::exp(-dt_s / tau) : target;
    }
    if (!fem_wires && !own && !reduced) return;
    if (tendons.empty()) {
      for (const SoftMuscle& muscle : model.muscles) {
        FemTendon t;
        t.nodes_a = muscle.a.nodes;
        t.nodes_b = muscle.b.nodes;
        t.weights_a = muscle.a.weights;
        t.weights_b = muscle.b.weights;
        t.stiffness_n_m = p.max_force_n / (p.ramp * p.strain * muscle.rest_length_m);
        tendons.push_back(std::move(t));
      }
    }
    for (size_t i = 0; i < model.muscles.size(); ++i) {
      tendons[i].rest_length_m = model.muscles[i].rest_length_m * (1.0 - p.strain * heat[i]);
      tendons[i].max_tension_n = p.max_force_n * heat[i];
    }
    if (own || reduced) return;
    // Bullet's FEM body: the tension at the step's start, as reported.
    for (size_t i = 0; i < model.muscles.size(); ++i) {
      tension[i] = tendons[i].Tension((At(model.muscles[i].b) - At(model.muscles[i].a)).norm());
    }
  }

  // The position-based body's wires: links between every node carrying
  // weight in one end and every such node of the other (Bullet's links join
  // nodes), solved with the body's own links; heat shortens their rest
  // lengths by strain x h.
  std::vector<std::vector<int>> wire_links;  // per muscle, indices into body->m_links
  std::vector<std::vector<double>> wire_rest;  // their rest lengths when cold (m)

  void AddWireLinks() {
    btSoftBody::Material* wire = body->appendMaterial();
    wire->m_kLST = model.material.pbd_stiffness;
    wire->m_kAST = 1.0;
    wire->m_kVST = 1.0;
    for (const SoftMuscle& muscle : model.muscles) {
      wire_links.emplace_back();
      wire_rest.emplace_back();
      for (int a : muscle.a.nodes) {
        for (int b : muscle.b.nodes) {
          if (a == b) continue;
          body->appendLink(a, b, wire, false);
          wire_links.back().push_back(body->m_links.size() - 1);
          wire_rest.back().push_back(body->m_links[body->m_links.size() - 1].m_rl);
        }
      }
    }
  }

  // Links are two-sided: a wire shorter than its rest length pushes back
  // here (a one-sided rule, keeping the shorter length, ratchets the body
  // shut within seconds: measured).
  void SetWireRestLengths() {
    for (size_t i = 0; i < wire_links.size(); ++i) {
      const double scale = 1.0 - model.sma.strain * heat[i];
      for (size_t l = 0; l < wire_links[i].size(); ++l) {
        btSoftBody::Link& link = body->m_links[wire_links[i][l]];
        link.m_rl = wire_rest[i][l] * scale;
        link.m_c1 = link.m_rl * link.m_rl;  // Bullet's cached squared rest length
      }
    }
  }
};

SoftRobotWorld::SoftRobotWorld(const SoftRobotModel& model, const SoftSimOptions& options)
    : impl_(std::make_unique<Impl>(model, options)) {
  std::string error;
  if (!options.IsValid(&error)) throw InputError("soft robot: " + error);
  const SoftMaterial& m = model.material;
  if (options.body == SoftBodyKind::kPbd && !m.has_pbd) {
    throw InputError("soft robot '" + model.name + "': material '" + m.bulk.name +
                     "' has no pbd block (simulators.pbd); calibrate it with --sim pbd, or use --model fem");
  }
  Impl& w = *impl_;
  w.dt_s = SoftStep(model, options);
  const int n = model.num_nodes();
  w.on.assign(model.muscles.size(), false);
  w.heat.assign(model.muscles.size(), 0.0);
  // The position-based body has no forces to report.
  w.tension.assign(model.muscles.size(), options.body == SoftBodyKind::kPbd ? NAN : 0.0);
  w.before.assign(n, btVector3(0, 0, 0));
  const double gravity = 9.80665;
  if (options.body == SoftBodyKind::kSoftlabFem) {
    w.own = std::make_unique<FemBody>(SoftFemBodyModel(model, w.dt_s, options.softlab_fem_tolerance));
  } else if (options.body == SoftBodyKind::kReduced) {
    if (!options.reduced) {
      throw InputError("soft robot '" + model.name + "': the reduced body needs its trained model (softlab reduce, "
                       "then --reduced FILE)");
    }
    if (options.reduced->full->num_nodes != n) {
      throw InputError("soft robot '" + model.name + "': the reduced body was trained on a mesh of " +
                       std::to_string(options.reduced->full->num_nodes) + " nodes, not " + std::to_string(n));
    }
    // The modes and cubature serve any step, friction and material on their
    // mesh; the rest (the inertia's step, the ground, the stiffness) is this
    // world's, so a trained model made for others is remade for it.
    std::shared_ptr<const ReducedBodyModel> reduced = options.reduced;
    const FemBodyModel& trained = *reduced->full;
    const RobotMaterial& bulk = m.bulk;
    if (trained.options.dt_s != w.dt_s || trained.options.friction != model.friction ||
        trained.material.youngs_modulus_pa != bulk.youngs_modulus_pa ||
        trained.material.poisson_ratio != bulk.poisson_ratio || trained.material.damping_s != bulk.damping_s ||
        std::abs(trained.mass_kg.sum() - std::accumulate(model.node_mass_kg.begin(), model.node_mass_kg.end(), 0.0)) >
            1e-12 * trained.mass_kg.sum()) {
      reduced = MakeReducedBodyModel(SoftFemBodyModel(model, w.dt_s, options.softlab_fem_tolerance), reduced->modes,
                                     reduced->cubature, reduced->options);
    }
    w.reduced = std::make_unique<ReducedBody>(std::move(reduced));
  } else if (options.body == SoftBodyKind::kPbd) {
    w.pbd = std::make_unique<PositionBasedWorld>(gravity);
    const int iterations = options.pbd_iterations > 0 ? options.pbd_iterations : m.pbd_iterations;
    w.body = w.pbd->AddBody(model.mesh, model.node_mass_kg, {}, m.pbd_stiffness, m.pbd_damping, iterations);
    w.body->m_cfg.piterations = 0;
    w.iterations = iterations;
    w.AddWireLinks();
  } else {
    w.fem = std::make_unique<DeformableWorld>(gravity);
    FemSolverSettings settings;
    settings.relative_tolerance = options.fem_tolerance;
    settings.max_iterations = options.fem_iterations;
    w.fem->Configure(settings);
    w.body = w.fem->AddBody(model.mesh, model.node_mass_kg, {});
    // Undamped but for backward Euler's own numerical damping: Bullet's
    // Neo-Hookean damping term together with the projected ground contact
    // diverges within 0.3 s at damping_s = 5 ms (measured on the caterpillar).
    w.fem->AddNeoHookean(w.body, m.bulk.youngs_modulus_pa, m.bulk.poisson_ratio, 0.0);
    auto force = std::make_unique<WireForce>(&w.tendons);
    w.fem_wires = true;
    w.fem->AddForce(w.body, std::move(force));
  }
}

SoftRobotWorld::~SoftRobotWorld() = default;

void SoftRobotWorld::SetMuscle(int m, bool on) { impl_->on.at(m) = on; }

void SoftRobotWorld::Step() {
  Impl& w = *impl_;
  w.HeatAndPull();
  if (w.own || w.reduced) {
    if (w.own) {
      w.own->Step(nullptr, &w.tendons);
    } else {
      w.reduced->Step(nullptr, &w.tendons);
    }
    // The tension each wire ended the step with.
    for (size_t m = 0; m < w.tendons.size(); ++m) {
      w.tension[m] = w.tendons[m].Tension(MuscleLength(static_cast<int>(m)));
    }
    ++w.steps;
    return;
  }
  for (int n = 0; n < w.body->m_nodes.size(); ++n) w.before[n] = w.body->m_nodes[n].m_x;
  if (w.pbd) {
    w.SetWireRestLengths();
    w.pbd->Step(w.dt_s);  // integrates; the body's own position solve is off
    w.SolvePositions();
  } else {
    w.fem->Step(w.dt_s);
    w.ContactGround();
  }
  ++w.steps;
}

double SoftRobotWorld::time_s() const { return impl_->steps * impl_->dt_s; }
double SoftRobotWorld::dt_s() const { return impl_->dt_s; }
long SoftRobotWorld::steps() const { return impl_->steps; }
int SoftRobotWorld::num_nodes() const { return impl_->model.num_nodes(); }

double SoftRobotWorld::MuscleLength(int m) const {
  const SoftMuscle& muscle = impl_->model.muscles.at(m);
  return (impl_->At(muscle.b) - impl_->At(muscle.a)).norm();
}

double SoftRobotWorld::MuscleHeat(int m) const { return impl_->heat.at(m); }
double SoftRobotWorld::MuscleTension(int m) const { return impl_->tension.at(m); }
bool SoftRobotWorld::MuscleOn(int m) const { return impl_->on.at(m); }

Eigen::MatrixX3d SoftRobotWorld::NodePositions() const {
  Eigen::MatrixX3d x(num_nodes(), 3);
  for (int n = 0; n < num_nodes(); ++n) x.row(n) = impl_->X(n).transpose();
  return x;
}

Eigen::Vector3d SoftRobotWorld::CenterOfMass() const {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  double mass = 0.0;
  for (int n = 0; n < num_nodes(); ++n) {
    sum += impl_->model.node_mass_kg[n] * impl_->X(n);
    mass += impl_->model.node_mass_kg[n];
  }
  return sum / mass;
}

double SoftRobotWorld::LeadingEdgeX() const { return impl_->At(impl_->model.leading_edge).x(); }

Eigen::Vector3d SoftRobotWorld::MarkerPosition(int k) const { return impl_->At(impl_->model.markers.at(k).at); }

std::string SoftRobotWorld::CheckHealth() const {
  const Impl& w = *impl_;
  std::ostringstream why;
  for (int n = 0; n < num_nodes() && why.str().empty(); ++n) {
    const Eigen::Vector3d x = w.X(n);
    const Eigen::Vector3d v = w.V(n);
    if (!x.allFinite()) {
      why << "node " << n << " has a non-finite position";
    } else if (!(v.norm() <= w.options.max_speed_m_s)) {
      why << "node " << n << " moves at " << v.norm() << " m/s (limit " << w.options.max_speed_m_s << ")";
    } else if (x.z() < -0.005) {
      why << "node " << n << " is " << -x.z() * 1e3 << " mm into the ground";
    }
  }
  if (why.str().empty() && (w.fem || w.own || w.reduced)) {
    int count = 0;
    const int inverted = w.own       ? w.own->FirstInvertedTet(&count)
                         : w.reduced ? w.reduced->FirstInvertedTet(&count)
                                     : FindInvertedTet(*w.body);
    if (inverted >= 0) {
      why << "element " << inverted << " inverted";
      if (count > 1) why << " (and " << count - 1 << " more)";
    }
  }
  if (why.str().empty()) return "";
  return why.str() + " at t = " + FormatNumber(time_s()) + " s";
}

const FemTotals* SoftRobotWorld::SolverTotals() const { return impl_->own ? &impl_->own->totals() : nullptr; }
const ReducedBody* SoftRobotWorld::Reduced() const { return impl_->reduced.get(); }

void SoftSamples::Add(const SoftRobotModel& model, const SoftRobotWorld& world) {
  time_s.push_back(world.time_s());
  std::vector<Eigen::Vector3d> points;
  for (size_t k = 0; k < model.markers.size(); ++k) points.push_back(world.MarkerPosition(static_cast<int>(k)));
  markers.push_back(points);
  nodes.push_back(world.NodePositions());
  std::vector<double> h;
  for (size_t m = 0; m < model.muscles.size(); ++m) h.push_back(world.MuscleHeat(static_cast<int>(m)));
  heat.push_back(h);
}

}  // namespace softlab
