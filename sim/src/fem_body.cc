#include "softlab/sim/fem_body.h"

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <Eigen/SparseCholesky>
#include <memory>
#include <algorithm>
#include <cmath>
#include <deque>
#include <sstream>

#include "softlab/sim/held_factor.h"
#include "softlab/core/error.h"
#include "softlab/sim/elasticity.h"

namespace softlab {

bool FemBodyOptions::IsValid(std::string* error) const {
  std::ostringstream why;
  if (!(dt_s > 0) || !std::isfinite(dt_s)) {
    why << "the step must be positive (got " << dt_s << " s)";
  } else if (!gravity_m_s2.allFinite()) {
    why << "gravity must be finite";
  } else if (!(friction >= 0) || !std::isfinite(friction)) {
    why << "friction must be zero or positive (got " << friction << ")";
  } else if (!(tolerance > 0 && tolerance < 1)) {
    why << "solver tolerance must be in (0, 1) (got " << tolerance << ")";
  } else if (!(friction_penalty > 0) || !std::isfinite(friction_penalty)) {
    why << "the friction penalty must be positive (got " << friction_penalty << ")";
  } else if (!(friction_tolerance > 0 && friction_tolerance < 1)) {
    why << "the friction tolerance must be in (0, 1) (got " << friction_tolerance << ")";
  } else if (max_iterations < 1 || history < 1 || max_newton_iterations < 1 || contact_passes < 1) {
    why << "iteration limits, history and contact passes must be at least 1";
  }
  if (error != nullptr) *error = why.str();
  return why.str().empty();
}

std::string FemTotals::Summary() const {
  std::ostringstream out;
  out.precision(3);
  out << steps << " steps, " << static_cast<double>(iterations) / std::max(1L, steps)
      << " quasi-Newton iterations a step, " << fallbacks << " needed projected Newton (" << newton_iterations
      << " iterations), " << unconverged << " ended above the tolerance; the factor: "
      << static_cast<double>(factor_updates) / std::max(1L, steps) << " coordinates held or freed a step, "
      << refactorizations << " refactorisations";
  return out.str();
}

namespace {

using Mat3 = Eigen::Matrix3d;
using Vec3 = Eigen::Vector3d;
using Mat9 = Eigen::Matrix<double, 9, 9>;
using Vec9 = Eigen::Matrix<double, 9, 1>;
using Grad = Eigen::Matrix<double, 4, 3>;
using SparseMatrix = Eigen::SparseMatrix<double>;

[[noreturn]] void Refuse(const std::string& what) { throw InputError("softlab-fem: " + what); }

void CheckMaterial(const FemMaterial& m) {
  std::ostringstream why;
  if (!(m.youngs_modulus_pa > 0) || !std::isfinite(m.youngs_modulus_pa)) {
    why << "Young's modulus must be positive and finite (got " << m.youngs_modulus_pa << " Pa)";
  } else if (!(m.poisson_ratio > -1.0 && m.poisson_ratio < 0.5)) {
    why << "Poisson ratio must be in (-1, 0.5) (got " << m.poisson_ratio << ")";
  } else if (!(m.damping_s >= 0) || !std::isfinite(m.damping_s)) {
    why << "damping time must be zero or positive (got " << m.damping_s << " s)";
  }
  if (!why.str().empty()) Refuse(why.str());
}

Mat3 Cofactor(const Mat3& f) {
  Mat3 c;
  c.col(0) = f.col(1).cross(f.col(2));
  c.col(1) = f.col(2).cross(f.col(0));
  c.col(2) = f.col(0).cross(f.col(1));
  return c;
}

Mat3 Cross(const Vec3& v) {
  Mat3 m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

Mat9 ProjectToPositive(const Mat9& h) {
  Eigen::SelfAdjointEigenSolver<Mat9> eigen(0.5 * (h + h.transpose()));
  const Vec9 values = eigen.eigenvalues().cwiseMax(0.0);
  return eigen.eigenvectors() * values.asDiagonal() * eigen.eigenvectors().transpose();
}

// The viscous stress of the step dF = F - F_n: damping_s / h x F_n (2 mu0 S +
// lambda0 tr S I), S = sym(F_n^T dF), the Green strain rate with F_n lagged.
Mat3 ViscousStress(const FemBodyModel& m, const Mat3& fn, const Mat3& df, double* energy_density) {
  const Mat3 a = fn.transpose() * df;
  const Mat3 s = 0.5 * (a + a.transpose());
  const double c = m.material.damping_s / m.options.dt_s, tr = s.trace();
  if (energy_density != nullptr) *energy_density = 0.5 * c * (2.0 * m.mu0_pa * s.squaredNorm() + m.lambda0_pa * tr * tr);
  return c * fn * (2.0 * m.mu0_pa * s + m.lambda0_pa * tr * Mat3::Identity());
}

}  // namespace

// alpha = 1 + 3/4 mu / lambda puts the rest state at F = I.
double StableNeoHookeanEnergy(double mu_pa, double lambda_pa, const Eigen::Matrix3d& f, Eigen::Matrix3d* stress) {
  const Mat3 cof = Cofactor(f);
  const double ic = f.squaredNorm(), j = f.col(0).dot(cof.col(0));
  const double alpha = 1.0 + 0.75 * mu_pa / lambda_pa;
  const double rest = 0.5 * lambda_pa * (1 - alpha) * (1 - alpha) - 0.5 * mu_pa * std::log(4.0);
  if (stress != nullptr) *stress = mu_pa * (1.0 - 1.0 / (ic + 1.0)) * f + lambda_pa * (j - alpha) * cof;
  return 0.5 * mu_pa * (ic - 3.0) + 0.5 * lambda_pa * (j - alpha) * (j - alpha) - 0.5 * mu_pa * std::log(ic + 1.0) -
         rest;
}

Eigen::Matrix<double, 9, 9> StableNeoHookeanStressDerivative(double mu_pa, double lambda_pa, const Eigen::Matrix3d& f) {
  const double ic = f.squaredNorm(), j = f.determinant();
  const double alpha = 1.0 + 0.75 * mu_pa / lambda_pa;
  const Mat3 cof = Cofactor(f);
  const Eigen::Map<const Vec9> vf(f.data()), vc(cof.data());
  Mat9 h = mu_pa * (1.0 - 1.0 / (ic + 1.0)) * Mat9::Identity();
  h += 2.0 * mu_pa / ((ic + 1.0) * (ic + 1.0)) * vf * vf.transpose();
  h += lambda_pa * vc * vc.transpose();
  // The Hessian of det F: blocks of cross-product matrices of F's columns.
  const double s = lambda_pa * (j - alpha);
  const Mat3 c0 = Cross(f.col(0)), c1 = Cross(f.col(1)), c2 = Cross(f.col(2));
  h.block<3, 3>(0, 3) -= s * c2;
  h.block<3, 3>(0, 6) += s * c1;
  h.block<3, 3>(3, 0) += s * c2;
  h.block<3, 3>(3, 6) -= s * c0;
  h.block<3, 3>(6, 0) -= s * c1;
  h.block<3, 3>(6, 3) += s * c0;
  return h;
}

double FemTendon::Tension(double length_m) const {
  const double stretch = length_m - rest_length_m;
  return stretch > 0 ? std::min(max_tension_n, stiffness_n_m * stretch) : 0.0;
}

namespace {

// A tendon's weighted centroids at y, their distance and its potential
// (the integral of the tension: quadratic, then linear past full tension).
struct TendonState {
  Vec3 a{Vec3::Zero()}, b{Vec3::Zero()}, u{Vec3::Zero()};
  double length{0}, tension{0}, energy{0};
};

TendonState EvaluateTendon(const FemTendon& t, const Eigen::VectorXd& y) {
  TendonState s;
  for (size_t k = 0; k < t.nodes_a.size(); ++k) s.a += t.weights_a[k] * y.segment<3>(3 * t.nodes_a[k]);
  for (size_t k = 0; k < t.nodes_b.size(); ++k) s.b += t.weights_b[k] * y.segment<3>(3 * t.nodes_b[k]);
  s.length = (s.b - s.a).norm();
  if (s.length > 0) s.u = (s.b - s.a) / s.length;
  const double stretch = s.length - t.rest_length_m;
  s.tension = t.Tension(s.length);
  if (stretch > 0 && t.stiffness_n_m > 0) {
    const double full = t.max_tension_n / t.stiffness_n_m;  // stretch at full tension
    s.energy = stretch <= full ? 0.5 * t.stiffness_n_m * stretch * stretch
                               : t.max_tension_n * (stretch - 0.5 * full);
  }
  return s;
}

// Adds (dc/dy)^T v to *out, c = b - a the difference of a tendon's centroids:
// -w v on each node of group a, +w v on each of group b.
void AddOverTendon(const FemTendon& t, const Vec3& v, Eigen::VectorXd* out) {
  for (size_t k = 0; k < t.nodes_a.size(); ++k) out->segment<3>(3 * t.nodes_a[k]) -= t.weights_a[k] * v;
  for (size_t k = 0; k < t.nodes_b.size(); ++k) out->segment<3>(3 * t.nodes_b[k]) += t.weights_b[k] * v;
}

double StableNeoHookean(const FemBodyModel& m, const Mat3& f, Mat3* stress) {
  return StableNeoHookeanEnergy(m.mu_pa, m.lambda_pa, f, stress);
}

Mat9 StableNeoHookeanHessian(const FemBodyModel& m, const Mat3& f) {
  return StableNeoHookeanStressDerivative(m.mu_pa, m.lambda_pa, f);
}

// F = Ds Dm^-1 of tet t at positions y (3 #V, node-major).
Mat3 DeformationGradient(const FemBodyModel& m, const Eigen::VectorXd& y, int t) {
  const int* node = m.T.row(t).data();
  const Vec3 x0 = y.segment<3>(3 * node[0]);
  Mat3 ds;
  for (int a = 1; a < 4; ++a) ds.col(a - 1) = y.segment<3>(3 * node[a]) - x0;
  return ds * m.rest_inverse[t];
}

}  // namespace

std::shared_ptr<const FemBodyModel> MakeFemBodyModel(const TetMesh& mesh, const std::vector<double>& node_mass_kg,
                                                     const std::vector<int>& fixed, const FemMaterial& material,
                                                     const FemBodyOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) Refuse(error);
  CheckMaterial(material);
  auto model = std::make_shared<FemBodyModel>();
  FemBodyModel& m = *model;
  m.num_nodes = static_cast<int>(mesh.V.rows());
  m.T = mesh.T;
  m.rest = mesh.V;
  m.material = material;
  m.options = options;
  if (m.num_nodes == 0 || mesh.T.rows() == 0) Refuse("the mesh has no tetrahedra");
  if (!mesh.V.allFinite()) Refuse("the mesh has a non-finite node position");
  if (static_cast<int>(node_mass_kg.size()) != m.num_nodes) {
    Refuse("expected " + std::to_string(m.num_nodes) + " node masses, got " + std::to_string(node_mass_kg.size()));
  }
  m.fixed.assign(m.num_nodes, false);
  for (int n : fixed) {
    if (n < 0 || n >= m.num_nodes) Refuse("fixed node " + std::to_string(n) + " is not in the mesh");
    m.fixed[n] = true;
  }
  m.mass_kg.resize(m.num_nodes);
  for (int n = 0; n < m.num_nodes; ++n) {
    m.mass_kg[n] = node_mass_kg[n];
    if (!m.fixed[n] && !(node_mass_kg[n] > 0 && std::isfinite(node_mass_kg[n]))) {
      std::ostringstream what;
      what << "node " << n << " has mass " << node_mass_kg[n] << " kg (must be positive)";
      Refuse(what.str());
    }
  }

  const LameParameters snh = BulletNeoHookeanParameters(material.youngs_modulus_pa, material.poisson_ratio);
  const LameParameters small = LameFromYoungs(material.youngs_modulus_pa, material.poisson_ratio);
  m.mu_pa = snh.mu_pa;
  m.lambda_pa = snh.lambda_pa;
  m.mu0_pa = small.mu_pa;
  m.lambda0_pa = small.lambda_pa;

  // Rest shape operators; inverted, flat and degenerate elements are refused.
  const int num_tets = static_cast<int>(mesh.T.rows());
  m.rest_inverse.resize(num_tets);
  m.volume_m3.resize(num_tets);
  for (int t = 0; t < num_tets; ++t) {
    Vec3 x[4];
    for (int a = 0; a < 4; ++a) {
      const int n = mesh.T(t, a);
      if (n < 0 || n >= m.num_nodes) Refuse("tetrahedron " + std::to_string(t) + " names node " + std::to_string(n));
      x[a] = mesh.V.row(n).transpose();
    }
    Mat3 dm;
    double longest = 0.0;
    for (int a = 1; a < 4; ++a) dm.col(a - 1) = x[a] - x[0];
    for (int a = 0; a < 4; ++a) {
      for (int b = a + 1; b < 4; ++b) longest = std::max(longest, (x[a] - x[b]).norm());
    }
    const double volume = dm.determinant() / 6.0;
    if (!(volume > 1e-9 * longest * longest * longest)) {
      std::ostringstream what;
      what << "tetrahedron " << t << " is " << (volume < 0 ? "inverted" : "flat") << " (volume " << volume
           << " m^3, longest edge " << longest << " m)";
      Refuse(what.str());
    }
    m.rest_inverse[t] = dm.inverse();
    m.volume_m3[t] = volume;
  }
  double edges = 0.0;
  const auto edge_list = TetEdges(mesh.T);
  for (const auto& [a, b] : edge_list) edges += (mesh.V.row(a) - mesh.V.row(b)).norm();
  m.mean_edge_m = edges / static_cast<double>(edge_list.size());
  return model;
}

struct FemBody::Impl {
  const FemBodyModel& m;
  const int n;                   // nodes
  Eigen::VectorXd x, v;          // 3n, node-major (m, m/s)
  Eigen::VectorXd acceleration;  // of the last step, for the next step's guess
  Eigen::VectorXd x_n, target, force, mask;
  std::vector<Mat3> f_n;  // #T deformation gradients at the start of the step

  // Ground contact, per node: free or on the ground (z held at 0, the set
  // updated from the solve's reactions: Signorini). Friction on a node on the
  // ground by an augmented Lagrangian: with s its slide in the step (x, y),
  // its force is Proj_{|f| <= mu N}(lambda - rho s), the potential of that
  // force part of the step's; after each solve lambda takes that force, so
  // that when lambda stops changing a node inside the disk has not slid
  // (sticking) and one on its rim slides against mu N (Coulomb). lambda is
  // kept from step to step; rho is a multiple of the node's diagonal of the
  // initial Hessian, which carries it for every node on the ground.
  enum Contact : char { kFree, kStick, kSlip };
  std::vector<Contact> contact;
  std::vector<Eigen::Vector2d> lambda;     // the friction force's multiplier (N)
  std::vector<Eigen::Vector2d> anchor;     // where the slide is measured from (x, y): a sticking
                                           // node's since it stuck, so a slide within the
                                           // tolerance is taken back, not kept; else the step's start
  std::vector<double> rho;                 // its penalty (N/m)
  std::vector<double> normal_force;        // the ground's push (N), from the last solve
  Eigen::VectorXd extra;                   // the factor's added diagonal: rho on x and y of nodes on the ground
  std::vector<char> released, kept;        // let go in this step; let go and taken again (held to the end)
  Eigen::VectorXd external;                // this step's applied forces (N), friction apart
  const std::vector<FemTendon>* tendons{nullptr};  // this step's wires

  // The initial inverse Hessian: a Cholesky factor of M / h^2 + (1 +
  // damping_s / h) K, K the rest state's small-strain stiffness (free of
  // infinitesimal rigid motion), used in the frame of the body's present
  // rotation, with the rows of held coordinates decoupled (row updates as
  // nodes are held and freed). A held node holds all three coordinates, or
  // z alone on the ground, where the frame turns about z only, so the mask
  // is the same in the body's frame.
  std::unique_ptr<HeldFactor> factor;
  Mat3 rotation{Mat3::Identity()};

  // The full gradient (held coordinates too) at the solve's last point: the
  // forces the holds take, read by UpdateContact.
  Eigen::VectorXd gradient;

  // L-BFGS memory.
  std::deque<Eigen::VectorXd> s_hist, y_hist, py_hist;  // py: H0^-1 y
  std::deque<double> rho_hist;
  void ClearHistory() {
    s_hist.clear();
    y_hist.clear();
    py_hist.clear();
    rho_hist.clear();
  }

  explicit Impl(const FemBodyModel& model) : m(model), n(model.num_nodes) {
    x.resize(3 * n);
    for (int i = 0; i < n; ++i) x.segment<3>(3 * i) = m.rest.row(i).transpose();
    v = Eigen::VectorXd::Zero(3 * n);
    acceleration = Eigen::VectorXd::Zero(3 * n);
    f_n.assign(m.T.rows(), Mat3::Identity());
    force = Eigen::VectorXd::Zero(3 * n);
    mask = Eigen::VectorXd::Ones(3 * n);
    for (int i = 0; i < n; ++i) {
      if (m.fixed[i]) mask.segment<3>(3 * i).setZero();
    }
    const SparseMatrix base = BuildBase();
    factor = std::make_unique<HeldFactor>(base);
    rho.resize(n);
    for (int i = 0; i < n; ++i) rho[i] = m.options.friction_penalty * base.coeff(3 * i, 3 * i);
    extra = Eigen::VectorXd::Zero(3 * n);
    ResetContact();
  }

  void ResetContact() {
    contact.assign(n, kFree);
    lambda.assign(n, Eigen::Vector2d::Zero());
    anchor.assign(n, Eigen::Vector2d::Zero());
    normal_force.assign(n, 0.0);
    released.assign(n, 0);
    kept.assign(n, 0);
    if (!m.options.ground) return;
    for (int i = 0; i < n; ++i) {
      if (!m.fixed[i] && x[3 * i + 2] <= 0.0) {
        contact[i] = m.options.friction > 0 ? kStick : kSlip;
        anchor[i] = x.segment<2>(3 * i);
      }
    }
  }

  bool Held(int i, int c) const { return m.fixed[i] || (contact[i] != kFree && c == 2); }

  // The mask of free coordinates and the factor's added diagonal.
  void UpdateMask() {
    for (int i = 0; i < n; ++i) {
      for (int c = 0; c < 3; ++c) mask[3 * i + c] = Held(i, c) ? 0.0 : 1.0;
      const double d = Rubs(i) ? rho[i] : 0.0;
      extra[3 * i] = extra[3 * i + 1] = d;
    }
  }

  // The friction force on node i at slide s (N) and, if asked, its potential.
  Eigen::Vector2d Friction(int i, const Eigen::Vector2d& s, double* energy) const {
    const Eigen::Vector2d t = lambda[i] - rho[i] * s;
    const double r = m.options.friction * normal_force[i], norm = t.norm();
    if (norm <= r) {
      if (energy != nullptr) *energy = t.squaredNorm() / (2 * rho[i]);
      return t;
    }
    if (energy != nullptr) *energy = (r * norm - 0.5 * r * r) / rho[i];
    return r * t / norm;
  }
  bool Rubs(int i) const { return contact[i] != kFree && m.options.friction > 0; }

  SparseMatrix BuildBase() const {
    const double h = m.options.dt_s;
    const double scale = 1.0 + m.material.damping_s / h;
    const Mat9 c = StableNeoHookeanHessian(m, Mat3::Identity());  // the small-strain moduli
    std::vector<Eigen::Triplet<double>> entries;
    entries.reserve(m.T.rows() * 144 + 3 * n);
    for (int i = 0; i < 3 * n; ++i) entries.emplace_back(i, i, m.mass_kg[i / 3] / (h * h));
    for (int t = 0; t < m.T.rows(); ++t) {
      const Eigen::Matrix<double, 12, 12> ke = scale * ElementStiffness(t, c);
      for (int a = 0; a < 12; ++a) {
        const int row = 3 * m.T(t, a / 3) + a % 3;
        for (int b = 0; b < 12; ++b) entries.emplace_back(row, 3 * m.T(t, b / 3) + b % 3, ke(a, b));
      }
    }
    SparseMatrix base(3 * n, 3 * n);
    base.setFromTriplets(entries.begin(), entries.end());
    return base;
  }

  // V B^T D B, B taking the element's 12 coordinates (node-major) to vec(F).
  Eigen::Matrix<double, 12, 12> ElementStiffness(int t, const Mat9& d) const {
    Grad g;  // row a: node a's shape-function gradient
    g.row(0) = -m.rest_inverse[t].colwise().sum();
    g.bottomRows<3>() = m.rest_inverse[t];
    Eigen::Matrix<double, 9, 12> b = Eigen::Matrix<double, 9, 12>::Zero();
    for (int a = 0; a < 4; ++a) {
      for (int j = 0; j < 3; ++j) {
        for (int k = 0; k < 3; ++k) b(k + 3 * j, 3 * a + k) = g(a, j);
      }
    }
    return m.volume_m3[t] * b.transpose() * d * b;
  }

  // The stiff wires' part of the initial Hessian, k g g^T for each wire on
  // its spring's rise (g the gradient of its length), by Woodbury in the
  // body's frame: with Z = A^-1 G and S = K^-1 + G^T Z, H0^-1 = A^-1 - Z
  // S^-1 Z^T. Set when the holds are, and kept while the factor and the
  // rising wires (of the same wire list) are the same and none of their directions has turned in
  // the body's frame by more than kWireTurn: it is then the exact inverse of
  // A + G' K G'^T for the directions G' it was made with, turned with the
  // body, a preconditioner as good as a fresh one.
  Eigen::MatrixXd wire_z;  // in the body's frame
  Eigen::LDLT<Eigen::MatrixXd> wire_s;
  struct WireBasis {
    long factor_changes{-1};
    const std::vector<FemTendon>* tendons{nullptr};
    std::vector<int> rising;
    std::vector<Vec3> u;  // in the body's frame
  } wire_basis;
  static constexpr double kWireTurn = 0.02;  // rad

  void PrepareWires(const Eigen::VectorXd& y) {
    std::vector<int> rising;
    std::vector<Vec3> u;
    if (tendons != nullptr) {
      for (int j = 0; j < static_cast<int>(tendons->size()); ++j) {
        const FemTendon& tendon = (*tendons)[j];
        const TendonState s = EvaluateTendon(tendon, y);
        if (!(s.tension > 0 && s.tension < tendon.max_tension_n)) continue;
        rising.push_back(j);
        u.push_back(rotation.transpose() * s.u);
      }
    }
    const long factor_changes = factor->updates() + factor->factorizations();
    const int count = static_cast<int>(rising.size());
    bool same = wire_basis.factor_changes == factor_changes && wire_basis.tendons == tendons &&
                wire_basis.rising == rising;
    for (int j = 0; same && j < count; ++j) same = u[j].dot(wire_basis.u[j]) >= std::cos(kWireTurn);
    if (same) return;
    wire_basis = {factor_changes, tendons, rising, u};
    wire_z.resize(3 * n, 0);
    if (count == 0) return;
    Eigen::MatrixXd g = Eigen::MatrixXd::Zero(3 * n, count);
    for (int j = 0; j < count; ++j) {
      Eigen::VectorXd gj = Eigen::VectorXd::Zero(3 * n);
      AddOverTendon((*tendons)[rising[j]], u[j], &gj);
      g.col(j) = gj.cwiseProduct(mask);  // the holds are the same in the body's frame
    }
    wire_z = factor->Solve(g);  // the wires' columns in one pass over the factor
    Eigen::MatrixXd s = g.transpose() * wire_z;
    for (int j = 0; j < count; ++j) s(j, j) += 1.0 / (*tendons)[rising[j]].stiffness_n_m;
    wire_s.compute(s);
  }

  // H0^-1 q on the free coordinates: A turned with the body, A^-1 = R
  // A_body^-1 R^T node by node.
  Eigen::VectorXd Precondition(const Eigen::VectorXd& q) const {
    Eigen::VectorXd local = Turn(rotation.transpose(), q);
    Eigen::VectorXd r = factor->Solve(local);
    if (wire_z.cols() > 0) r -= wire_z * wire_s.solve(wire_z.transpose() * local);
    return mask.asDiagonal() * Turn(rotation, r);
  }

  // Each node's 3-vector of q turned by `r`.
  Eigen::VectorXd Turn(const Mat3& r, const Eigen::VectorXd& q) const {
    Eigen::VectorXd out(3 * n);
    for (int i = 0; i < n; ++i) out.segment<3>(3 * i) = r * q.segment<3>(3 * i);
    return out;
  }

  // The incremental potential at y and, if asked, its gradient (all coordinates).
  double Evaluate(const Eigen::VectorXd& y, Eigen::VectorXd* grad) const {
    const double h = m.options.dt_s, inv_h2 = 1.0 / (h * h);
    const bool damped = m.material.damping_s > 0;
    double e = 0.0;
    if (grad != nullptr) *grad = -force;
    e -= force.dot(y);
    for (int i = 0; i < n; ++i) {
      if (m.fixed[i]) continue;
      const Vec3 d = y.segment<3>(3 * i) - target.segment<3>(3 * i);
      e += 0.5 * m.mass_kg[i] * inv_h2 * d.squaredNorm();
      if (grad != nullptr) grad->segment<3>(3 * i) += m.mass_kg[i] * inv_h2 * d;
    }
    for (int t = 0; t < m.T.rows(); ++t) {
      const Mat3 f = DeformationGradient(m, y, t);
      Mat3 p;
      double density = StableNeoHookean(m, f, grad != nullptr ? &p : nullptr);
      if (damped) {
        double viscous = 0.0;
        const Mat3 pv = ViscousStress(m, f_n[t], f - f_n[t], &viscous);
        density += viscous;
        if (grad != nullptr) p += pv;
      }
      e += m.volume_m3[t] * density;
      if (grad != nullptr) {
        // dE/dx_a = V P grad_a: V P Dm^-T for nodes 1 to 3, minus their sum for node 0.
        const int* node = m.T.row(t).data();
        const Mat3 nodal = m.volume_m3[t] * p * m.rest_inverse[t].transpose();
        for (int a = 1; a < 4; ++a) grad->segment<3>(3 * node[a]) += nodal.col(a - 1);
        grad->segment<3>(3 * node[0]) -= nodal.rowwise().sum();
      }
    }
    for (int i = 0; i < n; ++i) {
      if (!Rubs(i)) continue;
      double fe = 0.0;
      const Eigen::Vector2d f = Friction(i, y.segment<2>(3 * i) - anchor[i], &fe);
      e += fe;
      if (grad != nullptr) grad->segment<2>(3 * i) -= f;
    }
    if (tendons != nullptr) {
      for (const FemTendon& tendon : *tendons) {
        const TendonState s = EvaluateTendon(tendon, y);
        e += s.energy;
        if (grad == nullptr || s.tension == 0) continue;
        AddOverTendon(tendon, s.tension * s.u, grad);
      }
    }
    return e;
  }

  // Converged when `step`, the correction of the preconditioned residual
  // (exact for rigid motion, close for small-strain modes), is below the
  // tolerance times the displacement the step's forces make, y - x_n - h v_n
  // (infinity norms), or 1e-7 of the mean edge. Not the whole displacement
  // y - x_n: the solve starts from the last step's motion continued and
  // stops short of the solution on the same side every step, so a share of
  // h v_n left each step is an error of tolerance x v / h in the
  // acceleration (a block sliding on a slope: +11.6% at 1e-3), while a share
  // of the forced part is a share of the acceleration itself.
  bool Converged(const Eigen::VectorXd& y, const Eigen::VectorXd& step, double tolerance) const {
    const double forced = (y - x_n - m.options.dt_s * v).lpNorm<Eigen::Infinity>();
    return step.lpNorm<Eigen::Infinity>() <= tolerance * forced + 1e-7 * m.mean_edge_m;
  }

  // Backtracking (Armijo) along d from y, each shorter step the minimum of
  // the quadratic through the energy, its slope at y and the failed trial,
  // kept within [0.1, 0.5] of the failed one; false if no decrease was found.
  bool LineSearch(Eigen::VectorXd* y, double* e, Eigen::VectorXd* g, const Eigen::VectorXd& d) {
    const double slope = g->dot(d);
    double step = 1.0;
    for (int tries = 0; tries < 40; ++tries) {
      const Eigen::VectorXd trial = *y + step * d;
      Eigen::VectorXd trial_g;
      const double trial_e = Evaluate(trial, &trial_g);
      if (trial_e <= *e + 1e-4 * step * slope + 1e-12 * std::abs(*e)) {
        *y = trial;
        *e = trial_e;
        gradient = trial_g;
        *g = trial_g.cwiseProduct(mask);
        return true;
      }
      const double curvature = (trial_e - *e - slope * step) / (step * step);
      const double shorter = curvature > 0 && std::isfinite(curvature) ? -slope / (2 * curvature) : 0.5 * step;
      step = std::clamp(shorter, 0.1 * step, 0.5 * step);
    }
    return false;
  }

  // L-BFGS on the free coordinates from y; iterations counted into *count.
  // The correction pairs are kept across a step's passes: a multiplier's
  // change only shifts the gradient of a sticking node's friction potential.
  // One solve with the factor an iteration: z = H0^-1 g is the preconditioned
  // correction the convergence test reads, and as H0^-1 is linear and fixed
  // within a step's passes (the history is cleared when the holds change),
  // H0^-1 of a pair's gradient change is the change of z, kept with the pair,
  // so the two-loop recursion needs no solve of its own.
  bool SolveQuasiNewton(Eigen::VectorXd* y, int* count) {
    double e = Evaluate(*y, &gradient);
    Eigen::VectorXd g = gradient.cwiseProduct(mask);
    std::vector<double> alpha(m.options.history);
    Eigen::VectorXd z_old, s, dy;
    bool pending = false;  // a pair (s, dy) whose H0^-1 dy waits for the next z
    for (int k = 0; k < m.options.max_iterations; ++k) {
      const Eigen::VectorXd z = Precondition(g);
      if (pending) PushPair(s, dy, z - z_old);
      // Two-loop recursion, H0^-1 q = z - sum alpha_i H0^-1 y_i.
      Eigen::VectorXd q = g, d = z;
      const int pairs = static_cast<int>(s_hist.size());
      for (int i = pairs - 1; i >= 0; --i) {
        alpha[i] = rho_hist[i] * s_hist[i].dot(q);
        q -= alpha[i] * y_hist[i];
        d -= alpha[i] * py_hist[i];
      }
      for (int i = 0; i < pairs; ++i) {
        const double beta = rho_hist[i] * y_hist[i].dot(d);
        d += (alpha[i] - beta) * s_hist[i];
      }
      d = -d;
      if (Converged(*y, z, m.options.tolerance)) return true;
      if (!(g.dot(d) < 0)) {
        ClearHistory();
        d = -z;
      }
      const Eigen::VectorXd y_old = *y, g_old = g;
      if (!LineSearch(y, &e, &g, d)) return false;
      ++*count;
      s = *y - y_old;
      dy = g - g_old;
      z_old = z;
      pending = s.dot(dy) > 1e-14 * s.norm() * dy.norm();
    }
    return false;
  }

  void PushPair(const Eigen::VectorXd& s, const Eigen::VectorXd& dy, const Eigen::VectorXd& pdy) {
    if (static_cast<int>(s_hist.size()) == m.options.history) {
      s_hist.pop_front();
      y_hist.pop_front();
      py_hist.pop_front();
      rho_hist.pop_front();
    }
    s_hist.push_back(s);
    y_hist.push_back(dy);
    py_hist.push_back(pdy);
    rho_hist.push_back(1.0 / s.dot(dy));
  }

  // The projected Hessian of the incremental potential, clamped coordinates
  // decoupled.
  SparseMatrix AssembleHessian(const Eigen::VectorXd& y) const {
    const double h = m.options.dt_s, inv_h2 = 1.0 / (h * h);
    std::vector<Eigen::Triplet<double>> entries;
    entries.reserve(m.T.rows() * 144 + 5 * n);
    for (int i = 0; i < 3 * n; ++i) entries.emplace_back(i, i, mask[i] == 0.0 ? 1.0 : m.mass_kg[i / 3] * inv_h2);
    for (int t = 0; t < m.T.rows(); ++t) {
      const Mat3 f = DeformationGradient(m, y, t);
      Mat9 d = ProjectToPositive(StableNeoHookeanHessian(m, f));
      if (m.material.damping_s > 0) {
        // The viscous stress is linear in dF: its matrix column by column.
        for (int col = 0; col < 9; ++col) {
          Mat3 unit = Mat3::Zero();
          unit.data()[col] = 1.0;
          const Mat3 p = ViscousStress(m, f_n[t], unit, nullptr);
          d.col(col) += Eigen::Map<const Vec9>(p.data());
        }
      }
      const Eigen::Matrix<double, 12, 12> ke = ElementStiffness(t, d);
      for (int a = 0; a < 12; ++a) {
        const int row = 3 * m.T(t, a / 3) + a % 3;
        if (mask[row] == 0.0) continue;
        for (int c = 0; c < 12; ++c) {
          const int col = 3 * m.T(t, c / 3) + c % 3;
          if (mask[col] != 0.0) entries.emplace_back(row, col, ke(a, c));
        }
      }
    }
    if (tendons != nullptr) {
      // d2E/dc2 for c = b - a: k u u^T on the spring's rise, and T / L (I -
      // u u^T) (both positive semidefinite); c is linear in the nodes.
      for (const FemTendon& tendon : *tendons) {
        const TendonState s = EvaluateTendon(tendon, y);
        if (s.tension == 0 || s.length == 0) continue;
        Mat3 d = s.tension / s.length * (Mat3::Identity() - s.u * s.u.transpose());
        if (s.tension < tendon.max_tension_n) d += tendon.stiffness_n_m * s.u * s.u.transpose();
        std::vector<std::pair<int, double>> weights;  // node, dc/dx
        for (size_t k = 0; k < tendon.nodes_a.size(); ++k) {
          weights.emplace_back(tendon.nodes_a[k], -tendon.weights_a[k]);
        }
        for (size_t k = 0; k < tendon.nodes_b.size(); ++k) weights.emplace_back(tendon.nodes_b[k], tendon.weights_b[k]);
        for (const auto& [i, wi] : weights) {
          for (const auto& [j, wj] : weights) {
            for (int r = 0; r < 3; ++r) {
              if (mask[3 * i + r] == 0.0) continue;
              for (int c = 0; c < 3; ++c) {
                if (mask[3 * j + c] != 0.0) entries.emplace_back(3 * i + r, 3 * j + c, wi * wj * d(r, c));
              }
            }
          }
        }
      }
    }
    for (int i = 0; i < n; ++i) {
      if (!Rubs(i)) continue;
      const Eigen::Vector2d t = lambda[i] - rho[i] * (y.segment<2>(3 * i) - anchor[i]);
      const double r = m.options.friction * normal_force[i], norm = t.norm();
      Eigen::Matrix2d d = rho[i] * Eigen::Matrix2d::Identity();
      if (norm > r) d = r * rho[i] / norm * (Eigen::Matrix2d::Identity() - t * t.transpose() / (norm * norm));
      for (int r0 = 0; r0 < 2; ++r0) {
        for (int c0 = 0; c0 < 2; ++c0) entries.emplace_back(3 * i + r0, 3 * i + c0, d(r0, c0));
      }
    }
    SparseMatrix hessian(3 * n, 3 * n);
    hessian.setFromTriplets(entries.begin(), entries.end());
    return hessian;
  }

  // Projected Newton from y to a correction below `tolerance` x the step's
  // displacement; iterations counted into *count.
  bool SolveNewton(Eigen::VectorXd* y, double tolerance, int max_iterations, int* count) {
    double e = Evaluate(*y, &gradient);
    Eigen::VectorXd g = gradient.cwiseProduct(mask);
    Eigen::SimplicialLDLT<SparseMatrix> solver;
    for (int k = 0; k < max_iterations; ++k) {
      solver.compute(AssembleHessian(*y));
      if (solver.info() != Eigen::Success) return false;
      const Eigen::VectorXd d = (-solver.solve(g)).cwiseProduct(mask);
      if (Converged(*y, d, tolerance)) return true;
      if (!LineSearch(y, &e, &g, d)) return false;
      ++*count;
    }
    return false;
  }

  // Starts a step: inertial target, lagged deformation gradients, forces,
  // the preconditioner's frame and contact set.
  void BeginStep(const Eigen::MatrixX3d* f, const std::vector<FemTendon>* wires) {
    tendons = wires;
    const double h = m.options.dt_s;
    for (int i = 0; i < n; ++i) {
      if (contact[i] != kFree && x[3 * i + 2] < 0) x[3 * i + 2] = 0.0;  // taken below the ground
      if (contact[i] != kStick) anchor[i] = x.segment<2>(3 * i);
    }
    x_n = x;
    rotation = BodyRotation();
    std::fill(released.begin(), released.end(), 0);
    std::fill(kept.begin(), kept.end(), 0);
    target = x + h * v;
    for (int i = 0; i < n; ++i) target.segment<3>(3 * i) += h * h * m.options.gravity_m_s2;
    external.setZero(3 * n);
    if (f != nullptr) {
      for (int i = 0; i < n; ++i) external.segment<3>(3 * i) = f->row(i).transpose();
    }
    for (int t = 0; t < m.T.rows(); ++t) f_n[t] = DeformationGradient(m, x, t);
  }

  // The rotation that best maps the rest shape onto the present one
  // (mass-weighted, Kabsch); about z alone on the ground.
  Mat3 BodyRotation() const {
    Vec3 c = Vec3::Zero(), c0 = Vec3::Zero();
    double total = 0.0;
    for (int i = 0; i < n; ++i) {
      c += m.mass_kg[i] * x.segment<3>(3 * i);
      c0 += m.mass_kg[i] * m.rest.row(i).transpose();
      total += m.mass_kg[i];
    }
    c /= total;
    c0 /= total;
    Mat3 cov = Mat3::Zero();
    for (int i = 0; i < n; ++i) {
      cov += m.mass_kg[i] * (x.segment<3>(3 * i) - c) * (m.rest.row(i).transpose() - c0).transpose();
    }
    if (m.options.ground) {
      const double yaw = std::atan2(cov(1, 0) - cov(0, 1), cov(0, 0) + cov(1, 1));
      return Eigen::AngleAxisd(yaw, Vec3::UnitZ()).toRotationMatrix();
    }
    Eigen::JacobiSVD<Mat3> svd(cov, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Mat3 u = svd.matrixU();
    if ((u * svd.matrixV().transpose()).determinant() < 0) u.col(2) = -u.col(2);
    return u * svd.matrixV().transpose();
  }

  // The first guess: the last step's motion continued (a body at rest or in
  // free fall starts converged), clamped nodes in place.
  Eigen::VectorXd Guess() const {
    const double h = m.options.dt_s;
    Eigen::VectorXd y = x_n + h * v + h * h * acceleration;
    PlaceHeld(&y);
    return y;
  }

  void PlaceHeld(Eigen::VectorXd* y) const {
    for (int i = 0; i < n; ++i) {
      if (m.fixed[i]) y->segment<3>(3 * i) = x_n.segment<3>(3 * i);
      if (contact[i] != kFree) (*y)[3 * i + 2] = 0.0;
    }
  }

  // Holds, factor and friction for the next solve.
  void Prepare() {
    UpdateMask();
    factor->SetFree(mask, extra);
    force = external;
  }

  // Signorini from the solve's reactions (the gradient the hold of z takes
  // is the ground's push): a node the ground would have to pull is let go, a
  // free node below the ground is taken. Coulomb by the multipliers' update.
  // True if a node was taken or let go, or a multiplier moved by more than
  // rho x friction_tolerance x the step's displacement. A node let go and then found
  // below the ground again is taken back and kept to the end of the step,
  // so the passes end.
  bool touched{false};  // the last UpdateContact took or let go a node
  bool UpdateContact(const Eigen::VectorXd& y) {
    touched = false;
    if (!m.options.ground) return false;
    const Eigen::VectorXd& g = gradient;
    const double slack = m.options.friction_tolerance * (y - x_n).lpNorm<Eigen::Infinity>() + 1e-7 * m.mean_edge_m;
    bool changed = false;
    for (int i = 0; i < n; ++i) {
      if (m.fixed[i]) continue;
      if (contact[i] == kFree) {
        if (y[3 * i + 2] < 0) {
          contact[i] = m.options.friction > 0 ? kStick : kSlip;
          lambda[i].setZero();
          anchor[i] = x_n.segment<2>(3 * i);
          normal_force[i] = 0.0;
          kept[i] = released[i];
          changed = touched = true;
        }
        continue;
      }
      // The ground's push: the gradient the hold of z takes.
      const double push = g[3 * i + 2];
      if (push < 0 && !kept[i]) {
        contact[i] = kFree;
        released[i] = 1;
        normal_force[i] = 0.0;
        lambda[i].setZero();
        changed = touched = true;
        continue;
      }
      if (m.options.friction == 0) {
        normal_force[i] = std::max(push, 0.0);
        continue;
      }
      if (normal_force[i] == 0) {
        // The solve had no push to bound the friction (the node has just
        // touched): it keeps its anchor and state until the next solve.
        normal_force[i] = std::max(push, 0.0);
        changed = changed || push > 0;
        continue;
      }
      const Eigen::Vector2d s = y.segment<2>(3 * i) - anchor[i];
      const Eigen::Vector2d f = Friction(i, s, nullptr);
      if ((f - lambda[i]).norm() > rho[i] * slack) changed = true;
      lambda[i] = f;
      normal_force[i] = std::max(push, 0.0);
      contact[i] = f.norm() < m.options.friction * normal_force[i] * (1 - 1e-9) ? kStick : kSlip;
    }
    return changed;
  }

  // Ends a step: velocities.
  void EndStep(const Eigen::VectorXd& y) {
    const Eigen::VectorXd v_new = (y - x_n) / m.options.dt_s;
    acceleration = (v_new - v) / m.options.dt_s;
    v = v_new;
    x = y;
  }

  // One step: solves with `solve` (true if converged), re-solving while the
  // contact set changes (up to contact_passes); counts into *stats.
  template <typename Solve>
  void StepWith(const Eigen::MatrixX3d* f, const std::vector<FemTendon>* wires, FemStepStats* stats, Solve solve) {
    BeginStep(f, wires);
    Eigen::VectorXd y = Guess();
    *stats = FemStepStats();
    for (int pass = 0; pass < m.options.contact_passes; ++pass) {
      Prepare();
      if (pass > 0) PlaceHeld(&y);
      // The preconditioner (holds, friction diagonal, wires) changes only
      // with the holds, so the pairs' H0^-1 y stay valid between passes.
      if (pass == 0 || touched) {
        PrepareWires(y);
        ClearHistory();
      }
      stats->converged = solve(&y);
      // What changes after the last pass takes effect from the next step.
      if (!UpdateContact(y)) break;
    }
    EndStep(y);
    tendons = nullptr;
    for (int i = 0; i < n; ++i) {
      stats->contacts += contact[i] != kFree;
      stats->sticking += contact[i] == kStick;
    }
  }
};

FemBody::FemBody(std::shared_ptr<const FemBodyModel> model)
    : model_(std::move(model)), impl_(std::make_unique<Impl>(*model_)) {}

FemBody::~FemBody() = default;

void FemBody::Step(const Eigen::MatrixX3d* force, const std::vector<FemTendon>* tendons) {
  Impl& w = *impl_;
  const FemBodyOptions& o = model_->options;
  const long factorizations = w.factor->factorizations(), updates = w.factor->updates();
  bool fell_back = false;
  w.StepWith(force, tendons, &last_, [&](Eigen::VectorXd* y) {
    if (w.SolveQuasiNewton(y, &last_.iterations)) return true;
    fell_back = true;
    return w.SolveNewton(y, o.tolerance, o.max_newton_iterations, &last_.newton_iterations);
  });
  last_.refactorizations = static_cast<int>(w.factor->factorizations() - factorizations);
  last_.factor_updates = static_cast<int>(w.factor->updates() - updates);
  ++totals_.steps;
  totals_.iterations += last_.iterations;
  totals_.newton_iterations += last_.newton_iterations;
  totals_.fallbacks += fell_back;
  totals_.refactorizations += last_.refactorizations;
  totals_.factor_updates += last_.factor_updates;
  totals_.unconverged += !last_.converged;
}

void FemBody::StepNewton(double tolerance, const Eigen::MatrixX3d* force, const std::vector<FemTendon>* tendons) {
  Impl& w = *impl_;
  w.StepWith(force, tendons, &last_,
             [&](Eigen::VectorXd* y) { return w.SolveNewton(y, tolerance, 100, &last_.newton_iterations); });
  ++totals_.steps;
}

Eigen::MatrixX3d FemBody::Positions() const {
  Eigen::MatrixX3d p(model_->num_nodes, 3);
  for (int i = 0; i < model_->num_nodes; ++i) p.row(i) = impl_->x.segment<3>(3 * i).transpose();
  return p;
}

Eigen::MatrixX3d FemBody::Velocities() const {
  Eigen::MatrixX3d p(model_->num_nodes, 3);
  for (int i = 0; i < model_->num_nodes; ++i) p.row(i) = impl_->v.segment<3>(3 * i).transpose();
  return p;
}

Eigen::Vector3d FemBody::Position(int node) const { return impl_->x.segment<3>(3 * node); }
Eigen::Vector3d FemBody::Velocity(int node) const { return impl_->v.segment<3>(3 * node); }

void FemBody::SetState(const Eigen::MatrixX3d& positions, const Eigen::MatrixX3d& velocities) {
  for (int i = 0; i < model_->num_nodes; ++i) {
    impl_->x.segment<3>(3 * i) = positions.row(i).transpose();
    impl_->v.segment<3>(3 * i) = velocities.row(i).transpose();
  }
  impl_->acceleration.setZero();
  impl_->ResetContact();
}

double FemBody::ElasticEnergy() const {
  double e = 0.0;
  const FemBodyModel& m = *model_;
  for (int t = 0; t < m.T.rows(); ++t) e += m.volume_m3[t] * StableNeoHookean(m, DeformationGradient(m, impl_->x, t), nullptr);
  return e;
}

double FemBody::KineticEnergy() const {
  double e = 0.0;
  for (int i = 0; i < model_->num_nodes; ++i) {
    if (!model_->fixed[i]) e += 0.5 * model_->mass_kg[i] * impl_->v.segment<3>(3 * i).squaredNorm();
  }
  return e;
}

double FemBody::TotalEnergy() const {
  double potential = 0.0;
  for (int i = 0; i < model_->num_nodes; ++i) {
    if (!model_->fixed[i]) potential -= model_->mass_kg[i] * model_->options.gravity_m_s2.dot(impl_->x.segment<3>(3 * i));
  }
  return ElasticEnergy() + KineticEnergy() + potential;
}

int FemBody::FirstInvertedTet(int* count) const {
  const FemBodyModel& m = *model_;
  int first = -1, inverted = 0;
  for (int t = 0; t < m.T.rows(); ++t) {
    const Vec3 x0 = impl_->x.segment<3>(3 * m.T(t, 0));
    Mat3 ds;
    for (int a = 1; a < 4; ++a) ds.col(a - 1) = impl_->x.segment<3>(3 * m.T(t, a)) - x0;
    if (!(ds.determinant() > 0)) {
      if (first < 0) first = t;
      ++inverted;
    }
  }
  if (count != nullptr) *count = inverted;
  return first;
}

bool FemBody::OnGround(int node) const { return impl_->contact.at(node) != Impl::kFree; }
bool FemBody::Sticking(int node) const { return impl_->contact.at(node) == Impl::kStick; }
double FemBody::NormalForce(int node) const { return impl_->normal_force.at(node); }

}  // namespace softlab
