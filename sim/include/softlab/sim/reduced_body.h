#pragma once
// A reduced-order soft body: the softlab-fem body (fem_body.h) restricted to
// a floating frame and a few deformation modes,
//   x_i = c + R (X_i + Phi_i q),
// X_i the rest position of node i about the rest centre of mass, Phi (3V by
// K) modes in the body's frame that are mass-orthonormal and mass-orthogonal
// to the six rigid motions of the rest shape, so (c, R) is the body's centre
// of mass and a rotation that is exact for any rigid motion, and q its shape.
// After Goury and Duriez (IEEE T-RO 2018): the modes are the principal
// components of full-body snapshots (PodModes), and the internal forces are
// hyper-reduced by energy-conserving sampling and weighting (EcswCubature,
// Farhat, Chapman and Avery 2015): a few elements with non-negative weights
// stand in for the whole mesh.
//
// Each step is backward Euler posed, like the full body's, as the minimum of
// the incremental potential, over (c, R, q):
//   |x - x_n - h v_n - h^2 g|_M^2 / (2 h^2) + sum_e w_e V_e Psi(F_e(q))
//   + damping_s / (2 h) |q - q_n|_K0^2 + ground + friction + wires - f . x,
// with the inertia from mass moments precomputed over every node (with
// y = X + Phi q and the body's state a step before, it is a quadratic form
// in [1; q] of 9 matrices of size K + 1, so a step costs no work per node
// but on the ground's nodes), the elastic energy on the cubature elements,
// the damping
// on the rest small-strain stiffness in the modes (K0 = Phi^T K Phi), the
// ground z = 0 as a stiff penalty on the surface nodes, Coulomb friction as a
// smoothed potential of each surface node's slide in the step with the
// normal force of the step before (after Li et al., IPC, 2020), and the
// wires (FemTendon) as in the full body. Newton's method in (dc, dtheta, dq)
// from the last step's motion continued, with R updated by the exponential
// map; the Hessian uses K0 for the elastic part (exact at rest, positive
// definite) and the Gauss-Newton part of the inertia and the ground, and a
// backtracking line search on the potential. It stops when the correction's
// mass-weighted motion is below `tolerance` of the step's.
// A ReducedBodyModel is immutable and shared; a ReducedBody is one world's state.

#include <Eigen/Core>
#include <array>
#include <memory>
#include <string>
#include <vector>

#include "softlab/sim/fem_body.h"

namespace softlab {

/// Mass-weighted best rigid fit of positions x (#V by 3) to the rest shape:
/// the rotation R and centre of mass c minimising sum m_i |c + R X_i - x_i|^2.
void BodyFrame(const FemBodyModel& model, const Eigen::MatrixX3d& x, Eigen::Matrix3d* rotation,
               Eigen::Vector3d* centre);

/// The shape of positions x in the body's frame: R^T (x_i - c) - X_i, node-major (3V).
Eigen::VectorXd LocalDisplacement(const FemBodyModel& model, const Eigen::MatrixX3d& x);

struct PodModes {
  Eigen::MatrixXd modes;              // 3V by K, node-major rows
  Eigen::VectorXd singular_values;    // of every mass-weighted snapshot direction, largest first
  double energy_captured{0.0};        // sum of the K squared singular values over all of them
};

/// The first `count` mass-weighted principal components of the local
/// displacements (3V each), the rigid motions of the rest shape projected
/// out first; mass-orthonormal. InputError for no snapshots or count < 1.
PodModes ComputePodModes(const FemBodyModel& model, const std::vector<Eigen::VectorXd>& displacements, int count);

/// Modes for the ground's nodes: the responses of the step's operator at
/// rest, M / h^2 + K0, to a unit force on each of `nodes` in x, y and z,
/// without what the rigid motions and `modes` span, reduced to their first
/// `count` principal components; mass-orthonormal and mass-orthogonal to
/// both (fewer when the responses span fewer).
Eigen::MatrixXd GroundResponseModes(const FemBodyModel& model, const Eigen::MatrixXd& modes,
                                    const std::vector<int>& nodes, int count);

/// The coordinates q of a local displacement (3V) in mass-orthonormal
/// modes (3V by K): Phi^T M d, its mass-weighted projection.
Eigen::VectorXd ModalCoordinates(const FemBodyModel& model, const Eigen::MatrixXd& modes,
                                 const Eigen::VectorXd& displacement);

struct Cubature {
  std::vector<int> elements;    // tets
  std::vector<double> weights;  // one each, > 0
  double training_error{0.0};   // relative 2-norm error of the reduced forces over the training states
};

/// ECSW: non-negative weights on as few elements as the greedy non-negative
/// least squares needs (at most max_elements) for the weighted sum of the
/// elements' reduced elastic forces Phi_e^T f_e(q) to match the whole mesh's
/// within `tolerance` (relative, over every training shape q together).
Cubature EcswCubature(const FemBodyModel& model, const Eigen::MatrixXd& modes, const std::vector<Eigen::VectorXd>& shapes,
                      double tolerance, int max_elements);

struct ReducedBodyOptions {
  double contact_stiffness_n_m{0.0};  // the ground's penalty per node; 0 = the body's weight on a tenth of
                                      // its surface nodes sinks 10 micrometres
  double friction_velocity_m_s{1e-6}; // slides slower than this are static friction's (smoothed): a sticking
                                      // node creeps up to this fast (1e-4 let an evolved caterpillar gait
                                      // creep 19% farther over 15 s; 1e-7 moves it by 0.05%)
  double tolerance{1e-2};             // Newton: converged when the correction's mass-weighted RMS motion is
                                      // below tolerance x the step's (or 1e-7 of the mean edge); 1e-3 moves
                                      // the caterpillar's travel by 0.04% at 1.3x the iterations
  int max_iterations{20};
  int friction_passes{1};             // solves per step, the normal forces lagged from the pass before (1: from
                                      // the step before; on the caterpillar's wave its travel at 10 ms is
                                      // within 0.4% of 2.5 ms's, and 2 passes' within 0.6%, at 1.7x the cost)
};

/// The immutable part: the full model it was made from, the modes and the
/// cubature, and what every step needs precomputed.
struct ReducedBodyModel {
  std::shared_ptr<const FemBodyModel> full;
  Eigen::MatrixXd modes;               // 3V by K
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> modes_by_node;  // the same, row-major
  Cubature cubature;
  ReducedBodyOptions options;
  Eigen::MatrixX3d body_rest;          // #V by 3: rest positions about the rest centre of mass
  Eigen::VectorXd body_rest_flat;      // the same, node-major (3V)
  Eigen::Vector3d rest_centre;         // the rest centre of mass
  std::vector<Eigen::Matrix<double, 9, Eigen::Dynamic>> cubature_jacobians;  // dF/dq of each cubature element
  double mass_kg{0.0};
  Eigen::MatrixXd rest_stiffness;      // K by K: Phi^T K Phi at rest (small strain)
  std::array<Eigen::MatrixXd, 9> moments;  // W_uv (index 3u + v), K + 1 square: sum m Psi_i(u,:)^T Psi_i(v,:),
                                           // Psi_i = [X_i, Phi_i]; the inertia's mass moments of any shape
  std::vector<int> surface_nodes;      // checked against the ground
  double contact_stiffness_n_m{0.0};
  int num_modes() const { return static_cast<int>(modes.cols()); }
};

/// InputError for modes of the wrong size, a cubature naming a tet the mesh
/// does not have or a weight that is not positive, or invalid options.
std::shared_ptr<const ReducedBodyModel> MakeReducedBodyModel(std::shared_ptr<const FemBodyModel> full,
                                                             const Eigen::MatrixXd& modes, const Cubature& cubature,
                                                             const ReducedBodyOptions& options);

class ReducedBody {
 public:
  /// At rest: the body's rest shape (q = 0), unmoved.
  explicit ReducedBody(std::shared_ptr<const ReducedBodyModel> model);

  /// One backward Euler step with `force` (#V by 3, N) on the nodes and
  /// `tendons` pulling implicitly; nullptr for none.
  void Step(const Eigen::MatrixX3d* force = nullptr, const std::vector<FemTendon>* tendons = nullptr);

  const ReducedBodyModel& model() const { return *model_; }
  Eigen::MatrixX3d Positions() const;   // #V by 3 (m)
  Eigen::MatrixX3d Velocities() const;  // #V by 3 (m/s), (x - x_n) / h of the last step
  Eigen::Vector3d Position(int node) const;
  Eigen::Vector3d Velocity(int node) const;
  /// The first element of the whole mesh with det F <= 0, or -1; and how many there are.
  int FirstInvertedTet(int* count = nullptr) const;
  const Eigen::Vector3d& centre() const { return centre_; }
  const Eigen::Matrix3d& rotation() const { return rotation_; }
  const Eigen::VectorXd& shape() const { return shape_; }
  /// Places the body: frame and shape; velocities zero.
  void SetState(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& centre, const Eigen::VectorXd& shape);
  /// Every node's velocity (#V by 3, m/s), as the last step's (x - x_n) / h.
  void SetVelocities(const Eigen::MatrixX3d& velocities);

  double ElasticEnergy() const;  // on the cubature (J)
  double KineticEnergy() const;  // (J)
  int last_iterations() const { return last_iterations_; }
  long total_iterations() const { return total_iterations_; }
  long steps() const { return steps_; }

 private:
  std::shared_ptr<const ReducedBodyModel> model_;
  Eigen::Matrix3d rotation_;
  Eigen::Vector3d centre_;
  Eigen::VectorXd shape_;
  Eigen::Matrix3d previous_rotation_;  // the state a step before: the velocities are (x - x_p) / h
  Eigen::Vector3d previous_centre_;
  Eigen::VectorXd previous_shape_;
  Eigen::MatrixX3d positions_, velocities_;
  struct Anchor {  // one end of a wire in the body frame: rest + modes q
    std::vector<int> nodes;
    std::vector<double> weights;
    Eigen::Vector3d rest;
    Eigen::Matrix<double, 3, Eigen::Dynamic> modes;
  };
  std::vector<Anchor> anchors_;  // two a wire, kept while the wires are the same
  Eigen::VectorXd normal_force_;  // per surface node, the ground's push at the end of the last step (N)
  int last_iterations_{0};
  long total_iterations_{0};
  long steps_{0};
};

}  // namespace softlab
