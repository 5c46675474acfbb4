#pragma once
// softlab's own FEM soft body (`--model softlab-fem`): linear tetrahedra with
// the Stable Neo-Hookean energy (Smith, de Goes and Kim 2018) and the same
// Lame mapping as Bullet's FEM body (elasticity.h), stiffness-proportional
// damping on the Green strain rate, gravity, and the ground z = 0 with
// Coulomb friction. Each step is backward Euler posed as the minimisation of
// the incremental potential
//   E(x) = |x - x_n - h v_n - h^2 g|_M^2 / (2 h^2) + sum_e V_e Psi(F_e)
//          + damping(x - x_n) / h - f . x,
// solved by L-BFGS whose initial inverse Hessian is a sparse Cholesky factor
// (after Liu, Bouaziz and Kavan 2017), with a backtracking line search, to a
// tolerance on the correction, and projected Newton when the quasi-Newton
// iteration stalls; the line search's shorter steps are the minima of the
// quadratic through the failed trial. The initial Hessian is M / h^2 plus
// the rest state's small-strain stiffness (exact for rigid motion; turned
// with the body), updated row by row as coordinates are held and freed
// (held_factor.h), plus the stiffness of the wires on their spring's rise
// (Woodbury, kept while the wires' directions in the body's frame hold).
// Wires (FemTendon) are part of the potential.
// The ground z = 0 holds a node's z while it pushes (Signorini, from the
// solve's reactions). Coulomb friction is an augmented Lagrangian inside the
// step: a node on the ground feels Proj_{|f| <= mu N}(lambda - rho s), s its
// slide in the step, as part of the potential (smooth, so the same solve
// finds which nodes stick and which slide); after each solve lambda takes
// that force, and the step is solved again until lambda settles (a node
// inside its disk then has not slid; one on the rim slides against mu N).
// rho is in the initial Hessian of every node on the ground, so only touching
// and leaving the ground change the factor, and the result depends on rho
// only through the tolerance. N is the last solve's.
// A FemBodyModel is immutable and shared; a FemBody is one world's state.
// Used by the soft robot (soft_world.h), the stretch test and the tests.

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "softlab/meshing/tet_mesh.h"

namespace softlab {

struct FemMaterial {
  double youngs_modulus_pa{69e3};  // small-strain Young's modulus (Pa)
  double poisson_ratio{0.45};      // small-strain Poisson ratio, in (-1, 0.5)
  double damping_s{0.0};           // viscous stress = damping_s x the elastic stress of the strain rate (s)
};

struct FemBodyOptions {
  double dt_s{0.005};                           // step (s)
  Eigen::Vector3d gravity_m_s2{0, 0, -9.80665};  // (m/s^2)
  bool ground{false};                           // the plane z = 0, bodies above it
  double friction{0.8};                         // Coulomb coefficient with the ground
  double tolerance{1e-2};      // converged when the next correction is below tolerance x the
                               // displacement the step's forces make, |x - x_n - h v_n| (infinity
                               // norms), or 1e-7 of the mean edge
  int max_iterations{60};      // quasi-Newton iterations per solve before projected Newton takes over
  int history{8};              // L-BFGS correction pairs
  int max_newton_iterations{30};
  int contact_passes{8};       // solves per step while the contact set or the friction multipliers
                               // change; a change after the last takes effect from the next step
  double friction_penalty{0.5};     // rho, a multiple of each node's diagonal of the initial Hessian
  double friction_tolerance{1e-2};  // the multipliers have settled when none moves by more than rho x
                                    // this x the step's displacement (or 1e-7 of the mean edge)

  bool IsValid(std::string* error) const;
};

/// Stable Neo-Hookean energy density (J/m^3, zero at F = I) of Bullet's
/// parameterisation (mu, lambda from BulletNeoHookeanParameters):
///   Psi = mu/2 (I_C - 3) + lambda/2 (J - alpha)^2 - mu/2 log(I_C + 1),
/// alpha = 1 + 3/4 mu / lambda; and, if `stress` is given, the first Piola
/// stress P = mu (1 - 1/(I_C + 1)) F + lambda (J - alpha) cof F (Pa).
/// Defined for any F, inverted ones included.
double StableNeoHookeanEnergy(double mu_pa, double lambda_pa, const Eigen::Matrix3d& F, Eigen::Matrix3d* stress);

/// dP/dF (9 by 9, vec column-major: entry i + 3 j is F(i, j)) of the same energy (Pa).
Eigen::Matrix<double, 9, 9> StableNeoHookeanStressDerivative(double mu_pa, double lambda_pa, const Eigen::Matrix3d& F);

/// The immutable part: mesh, rest shape operators, masses, material, and the
/// options; shared by any number of FemBody worlds on any threads.
struct FemBodyModel {
  int num_nodes{0};
  Eigen::Matrix<int, Eigen::Dynamic, 4, Eigen::RowMajor> T;  // #T by 4 node indices, each tet's side by side
  Eigen::MatrixX3d rest;                                 // #V by 3 rest positions (m)
  std::vector<Eigen::Matrix3d> rest_inverse;             // #T: Dm^-1, Dm = [x1 - x0, x2 - x0, x3 - x0] at rest;
                                                         // row a - 1 is node a's shape-function gradient (1/m)
  std::vector<double> volume_m3;                         // #T rest volumes
  Eigen::VectorXd mass_kg;                               // #V lumped masses
  std::vector<bool> fixed;                               // #V: held at rest (clamped)
  double mu_pa{0}, lambda_pa{0};                         // Stable Neo-Hookean parameters (Bullet's mapping)
  double mu0_pa{0}, lambda0_pa{0};                       // small-strain Lame parameters (damping)
  double mean_edge_m{0};
  FemMaterial material;
  FemBodyOptions options;
};

/// Checks the mesh, masses and material and precomputes the rest operators.
/// Throws InputError, quoting the value, on a tet that is inverted or flat,
/// a non-finite node, a non-positive mass of a free node, E <= 0, nu outside
/// (-1, 0.5), a negative damping time, or invalid options.
std::shared_ptr<const FemBodyModel> MakeFemBodyModel(const TetMesh& mesh, const std::vector<double>& node_mass_kg,
                                                     const std::vector<int>& fixed, const FemMaterial& material,
                                                     const FemBodyOptions& options);

/// A wire between two groups of nodes, part of the step's implicit
/// potential: with L the distance of the groups' weighted centroids, its
/// tension is stiffness x (L - rest) up to max_tension, and 0 when L <= rest.
struct FemTendon {
  std::vector<int> nodes_a, nodes_b;
  std::vector<double> weights_a, weights_b;  // each group's sum to 1
  double rest_length_m{0};
  double max_tension_n{0};
  double stiffness_n_m{0};
  /// The tension at length L (N).
  double Tension(double length_m) const;
};

/// What the last step cost and what the contact set did.
struct FemStepStats {
  int iterations{0};         // quasi-Newton iterations, all passes
  int newton_iterations{0};  // projected Newton iterations (fallback), all passes
  int refactorizations{0};   // initial-Hessian factors computed afresh (many held coordinates changed)
  int factor_updates{0};     // coordinates held or freed in the factor one at a time
  int contacts{0};           // nodes on the ground at the end of the step
  int sticking{0};           // ... of them sticking
  bool converged{true};
};

/// Running totals over a FemBody's life.
struct FemTotals {
  long steps{0};
  long iterations{0};
  long newton_iterations{0};
  long fallbacks{0};         // steps that needed projected Newton
  long refactorizations{0};
  long factor_updates{0};
  long unconverged{0};       // steps that ended above the tolerance
  /// "S steps, I quasi-Newton iterations a step, F needed projected Newton
  /// (N iterations), U ended above the tolerance; the factor: C coordinates
  /// held or freed a step, R refactorisations".
  std::string Summary() const;
};

class FemBody {
 public:
  explicit FemBody(std::shared_ptr<const FemBodyModel> model);
  ~FemBody();
  FemBody(const FemBody&) = delete;
  FemBody& operator=(const FemBody&) = delete;

  /// One backward Euler step with `force` (#V by 3, N) acting on the nodes
  /// over it and `tendons` pulling implicitly; nullptr for none.
  void Step(const Eigen::MatrixX3d* force = nullptr, const std::vector<FemTendon>* tendons = nullptr);

  const FemBodyModel& model() const { return *model_; }
  Eigen::MatrixX3d Positions() const;   // #V by 3 (m)
  Eigen::MatrixX3d Velocities() const;  // #V by 3 (m/s)
  Eigen::Vector3d Position(int node) const;
  Eigen::Vector3d Velocity(int node) const;
  /// Replaces the state (#V by 3 each); contact states are reset.
  void SetState(const Eigen::MatrixX3d& positions, const Eigen::MatrixX3d& velocities);

  double ElasticEnergy() const;  // sum V Psi(F) (J)
  double KineticEnergy() const;  // (J)
  /// Elastic + kinetic + gravitational (J), the energy damping may only lower.
  double TotalEnergy() const;
  /// The first element with det F <= 0, or -1; and how many there are.
  int FirstInvertedTet(int* count = nullptr) const;
  bool OnGround(int node) const;
  bool Sticking(int node) const;
  double NormalForce(int node) const;  // the ground's push at the end of the last step (N)

  const FemStepStats& last_step() const { return last_; }
  const FemTotals& totals() const { return totals_; }

  /// One step solved by projected Newton alone to a relative correction of
  /// `tolerance` (the tests' converged reference); contact as in Step.
  void StepNewton(double tolerance, const Eigen::MatrixX3d* force = nullptr,
                  const std::vector<FemTendon>* tendons = nullptr);

 private:
  struct Impl;
  std::shared_ptr<const FemBodyModel> model_;
  std::unique_ptr<Impl> impl_;
  FemStepStats last_;
  FemTotals totals_;
};

}  // namespace softlab
