#include "bullet_world.h"

#include <BulletSoftBody/btDeformableGravityForce.h>
#include <BulletSoftBody/btDeformableNeoHookeanForce.h>

#include "softlab/sim/elasticity.h"

namespace softlab {

void DeformableSolver::Configure(const FemSolverSettings& settings) {
  setImplicit(settings.implicit);
  // Bullet's CG compares squared M^-1 norms: r.M^-1 r < tol * min(1, b.M^-1 b).
  m_cg.m_tolerance = settings.relative_tolerance * settings.relative_tolerance;
  m_cg.m_maxIterations = settings.max_iterations;
  m_cr.m_maxIterations = settings.max_iterations;
  m_maxNewtonIterations = settings.newton_iterations;
}

btSoftBody* NewSoftBody(btSoftBodyWorldInfo* info, const TetMesh& mesh,
                        const std::vector<double>& node_mass_kg, const std::vector<int>& fixed,
                        bool with_tetras, bool with_links) {
  const int num_nodes = static_cast<int>(mesh.V.rows());
  std::vector<btVector3> positions(num_nodes);
  std::vector<btScalar> masses(node_mass_kg.begin(), node_mass_kg.end());
  for (int n = 0; n < num_nodes; ++n) {
    positions[n] = btVector3(mesh.V(n, 0), mesh.V(n, 1), mesh.V(n, 2));
  }
  for (int n : fixed) masses[n] = 0;  // zero mass = infinite inertia in Bullet
  auto* body = new btSoftBody(info, num_nodes, positions.data(), masses.data());
  if (with_tetras) {
    for (int t = 0; t < mesh.T.rows(); ++t) {
      body->appendTetra(mesh.T(t, 0), mesh.T(t, 1), mesh.T(t, 2), mesh.T(t, 3));
    }
    body->initializeDmInverse();
    body->m_tetraScratches.resize(body->m_tetras.size());
    body->m_tetraScratchesTn.resize(body->m_tetras.size());
  }
  if (with_links) {
    for (const auto& [a, b] : TetEdges(mesh.T)) body->appendLink(a, b, nullptr, false);
  }
  body->m_cfg.collisions = 0;
  body->m_sleepingThreshold = 0;
  body->setActivationState(DISABLE_DEACTIVATION);
  return body;
}

// First inverted tet (non-positive volume), or -1.
int FindInvertedTet(const btSoftBody& body) {
  for (int t = 0; t < body.m_tetras.size(); ++t) {
    const btSoftBody::Tetra& tet = body.m_tetras[t];
    const btVector3 a = tet.m_n[1]->m_x - tet.m_n[0]->m_x;
    const btVector3 b = tet.m_n[2]->m_x - tet.m_n[0]->m_x;
    const btVector3 c = tet.m_n[3]->m_x - tet.m_n[0]->m_x;
    if (!(a.dot(b.cross(c)) > 0)) return t;
  }
  return -1;
}

DeformableWorld::DeformableWorld(double gravity_m_s2) : gravity_(0, 0, -gravity_m_s2) {
  constraint_solver_.setDeformableSolver(&solver_);
  world_ = std::make_unique<btDeformableMultiBodyDynamicsWorld>(
      &dispatcher_, &broadphase_, &constraint_solver_, &config_, &solver_);
  world_->setGravity(gravity_);
  world_->getWorldInfo().m_gravity = gravity_;
}

DeformableWorld::~DeformableWorld() {
  for (auto& body : bodies_) {
    world_->removeSoftBodyForce(body.get());
    world_->removeSoftBody(body.get());
  }
  world_.reset();
}

void DeformableWorld::AddForce(btSoftBody* body, std::unique_ptr<btDeformableLagrangianForce> force) {
  world_->addForce(body, force.get());
  forces_.push_back(std::move(force));
}

void DeformableWorld::Configure(const FemSolverSettings& settings) {
  solver_.Configure(settings);
  world_->setImplicit(settings.implicit);
  // Bullet initialises its KKT preconditioner only on the semi-implicit path;
  // the implicit path needs the projection solve (CG, mass preconditioner).
  world_->setUseProjection(settings.implicit);
}

btSoftBody* DeformableWorld::AddBody(const TetMesh& mesh, const std::vector<double>& node_mass_kg,
                                     const std::vector<int>& fixed) {
  bodies_.emplace_back(NewSoftBody(&world_->getWorldInfo(), mesh, node_mass_kg, fixed,
                                   /*with_tetras=*/true, /*with_links=*/false));
  btSoftBody* body = bodies_.back().get();
  world_->addSoftBody(body);
  forces_.push_back(std::make_unique<btDeformableGravityForce>(gravity_));
  world_->addForce(body, forces_.back().get());
  return body;
}

void DeformableWorld::AddNeoHookean(btSoftBody* body, double youngs_modulus_pa,
                                    double poisson_ratio, double damping_s) {
  const LameParameters bullet = BulletNeoHookeanParameters(youngs_modulus_pa, poisson_ratio);
  const LameParameters small_strain = LameFromYoungs(youngs_modulus_pa, poisson_ratio);
  auto force = std::make_unique<btDeformableNeoHookeanForce>(bullet.mu_pa, bullet.lambda_pa, 0.0);
  // Bullet scales its damping by its own (mu, lambda); set the physical ones.
  force->m_mu_damp = damping_s * small_strain.mu_pa;
  force->m_lambda_damp = damping_s * small_strain.lambda_pa;
  world_->addForce(body, force.get());
  forces_.push_back(std::move(force));
}

void DeformableWorld::Step(double dt_s) { world_->stepSimulation(dt_s, 0); }

PositionBasedWorld::PositionBasedWorld(double gravity_m_s2) {
  world_ = std::make_unique<btSoftRigidDynamicsWorld>(&dispatcher_, &broadphase_, &solver_,
                                                      &config_, nullptr);
  const btVector3 gravity(0, 0, -gravity_m_s2);
  world_->setGravity(gravity);
  world_->getWorldInfo().m_gravity = gravity;
  world_->getWorldInfo().air_density = 0;
}

PositionBasedWorld::~PositionBasedWorld() {
  for (auto& body : bodies_) world_->removeSoftBody(body.get());
  world_.reset();
}

btSoftBody* PositionBasedWorld::AddBody(const TetMesh& mesh,
                                        const std::vector<double>& node_mass_kg,
                                        const std::vector<int>& fixed, double stiffness,
                                        double damping, int iterations) {
  bodies_.emplace_back(NewSoftBody(&world_->getWorldInfo(), mesh, node_mass_kg, fixed,
                                   /*with_tetras=*/false, /*with_links=*/true));
  btSoftBody* body = bodies_.back().get();
  body->m_materials[0]->m_kLST = stiffness;
  body->m_cfg.kDP = damping;
  body->m_cfg.piterations = iterations;
  world_->addSoftBody(body);
  return body;
}

void PositionBasedWorld::Step(double dt_s) { world_->stepSimulation(dt_s, 0); }

}  // namespace softlab
