#pragma once
// Private to sim/: owners of the two Bullet worlds softlab drives, so every
// simulation (stretch test, and the soft bodies that follow) sets them up one
// way: SI units, gravity along -z, soft bodies built from a TetMesh, nothing
// asleep, and world, bodies and forces torn down in the right order.

#include <BulletSoftBody/btDeformableBodySolver.h>
#include <BulletSoftBody/btDeformableMultiBodyConstraintSolver.h>
#include <BulletSoftBody/btDeformableMultiBodyDynamicsWorld.h>
#include <BulletSoftBody/btSoftBody.h>
#include <BulletSoftBody/btSoftBodyRigidBodyCollisionConfiguration.h>
#include <BulletSoftBody/btSoftRigidDynamicsWorld.h>
#include <btBulletDynamicsCommon.h>

#include <memory>
#include <vector>

#include "softlab/meshing/tet_mesh.h"

namespace softlab {

/// Settings of Bullet's deformable solver that Bullet keeps protected.
struct FemSolverSettings {
  bool implicit{true};             // backward Euler on elastic forces too (else only damping)
  double relative_tolerance{1e-3};  // implicit: CG stops at |r|_{M^-1} <= tol |b|_{M^-1}
                                    // (Bullet's default is machine epsilon, squared norm)
  int max_iterations{50};           // Krylov iterations per step (Bullet's default is 300)
  int newton_iterations{1};        // Bullet's default is 1
};

/// btDeformableBodySolver with its Krylov and Newton settings reachable.
class DeformableSolver : public btDeformableBodySolver {
 public:
  void Configure(const FemSolverSettings& settings);
};

/// A btSoftBody on `mesh`: node masses `node_mass_kg` (#V), with the nodes in
/// `fixed` given zero inverse mass; tets appended (with Dm^-1 ready for FEM)
/// when `with_tetras`, unique tet edges appended as links when `with_links`.
btSoftBody* NewSoftBody(btSoftBodyWorldInfo* info, const TetMesh& mesh,
                        const std::vector<double>& node_mass_kg, const std::vector<int>& fixed,
                        bool with_tetras, bool with_links);

/// The first tet of `body` with non-positive volume, or -1.
int FindInvertedTet(const btSoftBody& body);

/// Bullet's FEM deformable world (btDeformableMultiBodyDynamicsWorld).
class DeformableWorld {
 public:
  explicit DeformableWorld(double gravity_m_s2);
  ~DeformableWorld();
  DeformableWorld(const DeformableWorld&) = delete;
  DeformableWorld& operator=(const DeformableWorld&) = delete;

  void Configure(const FemSolverSettings& settings);
  /// Adds a body (owned by the world) with gravity acting on it.
  btSoftBody* AddBody(const TetMesh& mesh, const std::vector<double>& node_mass_kg,
                      const std::vector<int>& fixed);
  /// Adds the Stable Neo-Hookean force with small-strain E (Pa) and nu, and
  /// stiffness-proportional damping: viscous stress = damping_s x (2 mu eps_dot
  /// + lambda tr(eps_dot) I) with the small-strain Lame parameters.
  void AddNeoHookean(btSoftBody* body, double youngs_modulus_pa, double poisson_ratio,
                     double damping_s);
  /// Adds a force (owned by the world) acting on `body`.
  void AddForce(btSoftBody* body, std::unique_ptr<btDeformableLagrangianForce> force);
  /// One step of dt seconds.
  void Step(double dt_s);

 private:
  btVector3 gravity_;
  btSoftBodyRigidBodyCollisionConfiguration config_;
  btCollisionDispatcher dispatcher_{&config_};
  btDbvtBroadphase broadphase_;
  DeformableSolver solver_;
  btDeformableMultiBodyConstraintSolver constraint_solver_;
  std::unique_ptr<btDeformableMultiBodyDynamicsWorld> world_;
  std::vector<std::unique_ptr<btSoftBody>> bodies_;
  std::vector<std::unique_ptr<btDeformableLagrangianForce>> forces_;
};

/// Bullet's classic position-based soft-body world (btSoftRigidDynamicsWorld).
class PositionBasedWorld {
 public:
  explicit PositionBasedWorld(double gravity_m_s2);
  ~PositionBasedWorld();
  PositionBasedWorld(const PositionBasedWorld&) = delete;
  PositionBasedWorld& operator=(const PositionBasedWorld&) = delete;

  /// Adds a link-only body: link stiffness kLST in (0, 1], velocity damping
  /// kDP in [0, 1], `iterations` position-solver iterations per step.
  btSoftBody* AddBody(const TetMesh& mesh, const std::vector<double>& node_mass_kg,
                      const std::vector<int>& fixed, double stiffness, double damping,
                      int iterations);
  void Step(double dt_s);

 private:
  btSoftBodyRigidBodyCollisionConfiguration config_;
  btCollisionDispatcher dispatcher_{&config_};
  btDbvtBroadphase broadphase_;
  btSequentialImpulseConstraintSolver solver_;
  std::unique_ptr<btSoftRigidDynamicsWorld> world_;
  std::vector<std::unique_ptr<btSoftBody>> bodies_;
};

}  // namespace softlab
