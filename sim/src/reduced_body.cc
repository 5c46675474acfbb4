#include "softlab/sim/reduced_body.h"

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <array>
#include <cmath>
#include <sstream>

#include "softlab/core/error.h"
#include "softlab/meshing/tet_mesh.h"

namespace softlab {
namespace {

using Mat3 = Eigen::Matrix3d;
using Vec3 = Eigen::Vector3d;
using Mat9 = Eigen::Matrix<double, 9, 9>;
using Vec9 = Eigen::Matrix<double, 9, 1>;

// The ground's default penalty sinks the body's weight on a tenth of its
// surface nodes by this much (1 micrometre is stiffer and follows softlab-fem
// less closely on the caterpillar: 0.17 against 0.14 mm RMS, measured).
constexpr double kDefaultSink = 1e-5;

Mat3 Cross(const Vec3& v) {
  Mat3 m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

Mat3 Exp(const Vec3& theta) {
  const double angle = theta.norm();
  if (angle < 1e-300) return Mat3::Identity();
  return Eigen::AngleAxisd(angle, theta / angle).toRotationMatrix();
}

// Shape-function gradients of tet e's four nodes (rows; node 0 minus the others' sum).
Eigen::Matrix<double, 4, 3> Gradients(const FemBodyModel& model, int e) {
  Eigen::Matrix<double, 4, 3> g;
  g.bottomRows<3>() = model.rest_inverse[e];
  g.row(0) = -g.bottomRows<3>().colwise().sum();
  return g;
}

// dF/dq of tet e (9 by K, vec column-major): F = I + reshape(G q).
Eigen::Matrix<double, 9, Eigen::Dynamic> ShapeJacobian(const FemBodyModel& model, const Eigen::MatrixXd& modes, int e) {
  const Eigen::Matrix<double, 4, 3> g = Gradients(model, e);
  Eigen::Matrix<double, 9, Eigen::Dynamic> G = Eigen::Matrix<double, 9, Eigen::Dynamic>::Zero(9, modes.cols());
  for (int a = 0; a < 4; ++a) {
    const int node = model.T(e, a);
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) G.row(i + 3 * j) += g(a, j) * modes.row(3 * node + i);
    }
  }
  return G;
}

Mat3 Deformation(const Eigen::Matrix<double, 9, Eigen::Dynamic>& G, const Eigen::VectorXd& q) {
  const Vec9 f = G * q;
  return Mat3::Identity() + Eigen::Map<const Mat3>(f.data());
}

// The six rigid motions of the rest shape about its centre of mass, mass-orthonormal (3V by 6).
Eigen::MatrixXd RigidModes(const FemBodyModel& model, const Eigen::MatrixX3d& body_rest) {
  const int n = model.num_nodes;
  Eigen::MatrixXd rigid = Eigen::MatrixXd::Zero(3 * n, 6);
  for (int i = 0; i < n; ++i) {
    for (int a = 0; a < 3; ++a) {
      rigid(3 * i + a, a) = 1;
      const Vec3 r = Vec3::Unit(a).cross(body_rest.row(i).transpose());
      rigid.block<3, 1>(3 * i, 3 + a) = r;
    }
  }
  return rigid;
}

Eigen::VectorXd NodeMasses3(const FemBodyModel& model) {
  Eigen::VectorXd m(3 * model.num_nodes);
  for (int i = 0; i < model.num_nodes; ++i) m.segment<3>(3 * i).setConstant(model.mass_kg[i]);
  return m;
}

// Mass-orthonormalises the columns of `basis` in order (modified Gram-Schmidt,
// twice), dropping those that depend on the ones before; `against` (already
// mass-orthonormal) is projected out first.
Eigen::MatrixXd MassOrthonormal(const Eigen::MatrixXd& basis, const Eigen::MatrixXd& against, const Eigen::VectorXd& m) {
  std::vector<Eigen::VectorXd> kept;
  for (int k = 0; k < basis.cols(); ++k) {
    Eigen::VectorXd v = basis.col(k);
    const double norm0 = std::sqrt(v.dot(m.cwiseProduct(v)));
    if (!(norm0 > 0)) continue;
    for (int pass = 0; pass < 2; ++pass) {
      for (int j = 0; j < against.cols(); ++j) v -= against.col(j) * against.col(j).dot(m.cwiseProduct(v));
      for (const Eigen::VectorXd& u : kept) v -= u * u.dot(m.cwiseProduct(v));
    }
    const double norm = std::sqrt(v.dot(m.cwiseProduct(v)));
    if (norm > 1e-8 * norm0) kept.push_back(v / norm);
  }
  Eigen::MatrixXd out(basis.rows(), static_cast<int>(kept.size()));
  for (size_t k = 0; k < kept.size(); ++k) out.col(static_cast<int>(k)) = kept[k];
  return out;
}

// Positions x (#V by 3) about their centre of mass, which goes to *centre.
Eigen::MatrixX3d AboutCentre(const FemBodyModel& model, const Eigen::MatrixX3d& x, Vec3* centre) {
  Vec3 c = Vec3::Zero();
  for (int i = 0; i < model.num_nodes; ++i) c += model.mass_kg[i] * x.row(i).transpose();
  *centre = c / model.mass_kg.sum();
  return x.rowwise() - centre->transpose();
}

Eigen::MatrixX3d BodyRest(const FemBodyModel& model) {
  Vec3 centre;
  return AboutCentre(model, model.rest, &centre);
}

// The best rigid fit (R, c) of positions x to the rest shape about its centre of mass, `rest`.
void Frame(const FemBodyModel& model, const Eigen::MatrixX3d& rest, const Eigen::MatrixX3d& x, Mat3* rotation,
           Vec3* centre) {
  const Eigen::MatrixX3d about = AboutCentre(model, x, centre);
  Mat3 h = Mat3::Zero();
  for (int i = 0; i < model.num_nodes; ++i) h += model.mass_kg[i] * about.row(i).transpose() * rest.row(i);
  const Eigen::JacobiSVD<Mat3> svd(h, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3 d = Mat3::Identity();
  d(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1 : 1;
  *rotation = svd.matrixU() * d * svd.matrixV().transpose();
}

using RowMatrix3 = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
using RowMatrixX = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// The body-frame positions y_flat = X + Phi q (node-major, one product with
// the modes) and the world positions x = c + R y of every node.
void Place(const ReducedBodyModel& model, const Mat3& r, const Vec3& c, const Eigen::VectorXd& q,
           Eigen::VectorXd* y_flat, Eigen::MatrixX3d* x) {
  y_flat->noalias() = model.body_rest_flat + model.modes * q;
  const Eigen::Map<const RowMatrix3> y(y_flat->data(), model.full->num_nodes, 3);
  x->noalias() = y * r.transpose();
  x->rowwise() += c.transpose();
}

// The smoothed Coulomb potential's profile of a slide y (IPC's f0) and its
// derivatives: f0 = y past eps, a cubic below that meets it smoothly.
double F0(double y, double eps) { return y >= eps ? y : -y * y * y / (3 * eps * eps) + y * y / eps + eps / 3; }
double F1OverY(double y, double eps) { return y >= eps ? 1 / y : -y / (eps * eps) + 2 / eps; }
double F1Prime(double y, double eps) { return y >= eps ? 0 : -2 * y / (eps * eps) + 2 / eps; }

// A wire's energy at length L: the integral of FemTendon::Tension.
double TendonEnergy(const FemTendon& t, double length) {
  const double stretch = length - t.rest_length_m;
  if (stretch <= 0 || t.max_tension_n <= 0) return 0;
  const double knee = t.max_tension_n / t.stiffness_n_m;
  if (stretch <= knee) return 0.5 * t.stiffness_n_m * stretch * stretch;
  return t.max_tension_n * (stretch - 0.5 * knee);
}

}  // namespace

void BodyFrame(const FemBodyModel& model, const Eigen::MatrixX3d& x, Eigen::Matrix3d* rotation,
               Eigen::Vector3d* centre) {
  Frame(model, BodyRest(model), x, rotation, centre);
}

namespace {

// The shape of x in its best-fit frame (r, c) about `rest`: R^T (x_i - c) - X_i, node-major.
Eigen::VectorXd LocalIn(const FemBodyModel& model, const Eigen::MatrixX3d& rest, const Eigen::MatrixX3d& x, Mat3* r,
                        Vec3* c) {
  Frame(model, rest, x, r, c);
  Eigen::VectorXd d(3 * model.num_nodes);
  for (int i = 0; i < model.num_nodes; ++i) {
    d.segment<3>(3 * i) = r->transpose() * (x.row(i).transpose() - *c) - rest.row(i).transpose();
  }
  return d;
}

}  // namespace

Eigen::VectorXd LocalDisplacement(const FemBodyModel& model, const Eigen::MatrixX3d& x) {
  Mat3 r;
  Vec3 c;
  return LocalIn(model, BodyRest(model), x, &r, &c);
}

Eigen::VectorXd ModalCoordinates(const FemBodyModel& model, const Eigen::MatrixXd& modes,
                                 const Eigen::VectorXd& displacement) {
  return modes.transpose() * NodeMasses3(model).cwiseProduct(displacement);
}

PodModes ComputePodModes(const FemBodyModel& model, const std::vector<Eigen::VectorXd>& displacements, int count) {
  if (displacements.empty()) throw InputError("reduce: no snapshots");
  if (count < 1) throw InputError("reduce: at least one mode is needed");
  const int rows = 3 * model.num_nodes;
  const Eigen::VectorXd m = NodeMasses3(model);
  const Eigen::MatrixXd rigid = MassOrthonormal(RigidModes(model, BodyRest(model)), Eigen::MatrixXd(rows, 0), m);
  Eigen::MatrixXd d(rows, static_cast<int>(displacements.size()));
  for (size_t s = 0; s < displacements.size(); ++s) {
    if (displacements[s].size() != rows) throw InputError("reduce: a snapshot of the wrong size");
    Eigen::VectorXd v = displacements[s];
    for (int j = 0; j < rigid.cols(); ++j) v -= rigid.col(j) * rigid.col(j).dot(m.cwiseProduct(v));
    d.col(static_cast<int>(s)) = v;
  }
  // The method of snapshots: the eigenvectors of D^T M D.
  const Eigen::MatrixXd gram = d.transpose() * m.asDiagonal() * d;
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(gram);
  const int n = static_cast<int>(gram.rows());
  PodModes out;
  out.singular_values.resize(n);
  double total = 0;
  for (int k = 0; k < n; ++k) {
    out.singular_values[k] = std::sqrt(std::max(eig.eigenvalues()[n - 1 - k], 0.0));
    total += std::max(eig.eigenvalues()[k], 0.0);
  }
  std::vector<Eigen::VectorXd> columns;
  double captured = 0;
  for (int k = 0; k < n && static_cast<int>(columns.size()) < count; ++k) {
    const double sigma = out.singular_values[k];
    // (The snapshot method's sigmas are good to about the square root of the
    // machine precision relative to the largest.)
    if (!(sigma > 1e-6 * std::max(out.singular_values[0], 1e-300))) break;
    columns.push_back(d * eig.eigenvectors().col(n - 1 - k) / sigma);
    captured += sigma * sigma;
  }
  Eigen::MatrixXd raw(rows, static_cast<int>(columns.size()));
  for (size_t k = 0; k < columns.size(); ++k) raw.col(static_cast<int>(k)) = columns[k];
  out.modes = MassOrthonormal(raw, rigid, m);
  out.energy_captured = total > 0 ? captured / total : 1.0;
  return out;
}

Eigen::MatrixXd GroundResponseModes(const FemBodyModel& model, const Eigen::MatrixXd& modes,
                                    const std::vector<int>& nodes, int count) {
  const int rows = 3 * model.num_nodes;
  const double h = model.options.dt_s;
  // The step's operator at rest, M / h^2 + K0 (K0 the small-strain stiffness).
  const Mat9 c0 = StableNeoHookeanStressDerivative(model.mu_pa, model.lambda_pa, Mat3::Identity());
  std::vector<Eigen::Triplet<double>> entries;
  for (int i = 0; i < rows; ++i) entries.emplace_back(i, i, model.mass_kg[i / 3] / (h * h));
  for (int e = 0; e < model.T.rows(); ++e) {
    const Eigen::Matrix<double, 4, 3> g = Gradients(model, e);
    Eigen::Matrix<double, 9, 12> jacobian = Eigen::Matrix<double, 9, 12>::Zero();  // dF/dx, vec column-major
    for (int a = 0; a < 4; ++a) {
      for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) jacobian(i + 3 * j, 3 * a + i) = g(a, j);
      }
    }
    const Eigen::Matrix<double, 12, 12> k = model.volume_m3[e] * jacobian.transpose() * c0 * jacobian;
    for (int a = 0; a < 4; ++a) {
      for (int b = 0; b < 4; ++b) {
        for (int i = 0; i < 3; ++i) {
          for (int j = 0; j < 3; ++j) {
            entries.emplace_back(3 * model.T(e, a) + i, 3 * model.T(e, b) + j, k(3 * a + i, 3 * b + j));
          }
        }
      }
    }
  }
  Eigen::SparseMatrix<double> a(rows, rows);
  a.setFromTriplets(entries.begin(), entries.end());
  const Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(a);
  if (solver.info() != Eigen::Success) throw InputError("reduce: the step's operator could not be factored");
  const Eigen::VectorXd m = NodeMasses3(model);
  const Eigen::MatrixXd rigid = MassOrthonormal(RigidModes(model, BodyRest(model)), Eigen::MatrixXd(rows, 0), m);
  Eigen::MatrixXd against(rows, rigid.cols() + modes.cols());
  against << rigid, modes;
  // The responses to a unit force in x, y and z at each node, without what
  // the rigid motions and the given modes already span; their principal
  // components, mass-weighted.
  std::vector<Eigen::VectorXd> responses;
  Eigen::VectorXd f = Eigen::VectorXd::Zero(rows);
  for (int node : nodes) {
    for (int axis = 0; axis < 3; ++axis) {
      f.setZero();
      f[3 * node + axis] = 1;
      Eigen::VectorXd r = solver.solve(f);
      for (int pass = 0; pass < 2; ++pass) {
        for (int j = 0; j < against.cols(); ++j) r -= against.col(j) * against.col(j).dot(m.cwiseProduct(r));
      }
      responses.push_back(r);
    }
  }
  if (responses.empty() || count < 1) return Eigen::MatrixXd(rows, 0);
  const PodModes pod = ComputePodModes(model, responses, count);
  return MassOrthonormal(pod.modes, against, m);
}

Cubature EcswCubature(const FemBodyModel& model, const Eigen::MatrixXd& modes, const std::vector<Eigen::VectorXd>& shapes,
                      double tolerance, int max_elements) {
  const int tets = static_cast<int>(model.T.rows());
  const int k = static_cast<int>(modes.cols());
  const int rows = k * static_cast<int>(shapes.size());
  if (shapes.empty()) throw InputError("reduce: no training shapes for the cubature");
  // Column e: element e's reduced elastic force in every training shape.
  Eigen::MatrixXd a(rows, tets);
  for (int e = 0; e < tets; ++e) {
    const auto G = ShapeJacobian(model, modes, e);
    for (size_t s = 0; s < shapes.size(); ++s) {
      Mat3 p;
      StableNeoHookeanEnergy(model.mu_pa, model.lambda_pa, Deformation(G, shapes[s]), &p);
      a.block(k * static_cast<int>(s), e, k, 1) = model.volume_m3[e] * G.transpose() * Eigen::Map<const Vec9>(p.data());
    }
  }
  const Eigen::VectorXd b = a.rowwise().sum();
  const Eigen::VectorXd atb = a.transpose() * b;
  const double target = tolerance * b.norm();
  // The active set, its weights, and its columns' Gram matrix (the normal
  // equations of the least squares on the set, kept as elements come and go).
  std::vector<int> set;
  Eigen::VectorXd w;
  Eigen::MatrixXd gram(0, 0);
  auto solve = [&]() {
    Eigen::VectorXd rhs(static_cast<int>(set.size()));
    for (size_t j = 0; j < set.size(); ++j) rhs[static_cast<int>(j)] = atb[set[j]];
    return Eigen::VectorXd(gram.ldlt().solve(rhs));
  };
  std::vector<char> in(tets, 0);
  Eigen::VectorXd r = b;
  while (r.norm() > target && static_cast<int>(set.size()) < std::min(max_elements, tets)) {
    const Eigen::VectorXd score = a.transpose() * r;
    int best = -1;
    for (int e = 0; e < tets; ++e) {
      if (!in[e] && (best < 0 || score[e] > score[best])) best = e;
    }
    if (best < 0 || !(score[best] > 0)) break;
    const int m = static_cast<int>(set.size());
    Eigen::MatrixXd grown(m + 1, m + 1);
    grown.topLeftCorner(m, m) = gram;
    for (int j = 0; j < m; ++j) grown(j, m) = grown(m, j) = a.col(set[j]).dot(a.col(best));
    grown(m, m) = a.col(best).squaredNorm();
    gram = grown;
    set.push_back(best);
    in[best] = 1;
    w.conservativeResize(m + 1);
    w[m] = 0;
    // Lawson-Hanson's inner loop: move towards the unconstrained least
    // squares solution as far as every weight stays positive.
    for (int guard = 0; guard < 3 * static_cast<int>(set.size()) + 10 && !set.empty(); ++guard) {
      const Eigen::VectorXd z = solve();
      if (z.minCoeff() > 0) {
        w = z;
        break;
      }
      double alpha = 1;
      for (int j = 0; j < z.size(); ++j) {
        if (z[j] <= 0) alpha = std::min(alpha, w[j] / (w[j] - z[j]));
      }
      w += alpha * (z - w);
      std::vector<int> keep;
      for (int j = 0; j < w.size(); ++j) {
        if (w[j] > 1e-14) {
          keep.push_back(j);
        } else {
          in[set[j]] = 0;
        }
      }
      Eigen::MatrixXd kept_gram(keep.size(), keep.size());
      Eigen::VectorXd kept_w(keep.size());
      std::vector<int> kept_set;
      for (size_t i = 0; i < keep.size(); ++i) {
        kept_w[static_cast<int>(i)] = w[keep[i]];
        kept_set.push_back(set[keep[i]]);
        for (size_t j = 0; j < keep.size(); ++j) kept_gram(i, j) = gram(keep[i], keep[j]);
      }
      set = kept_set;
      w = kept_w;
      gram = kept_gram;
    }
    r = b;
    for (size_t j = 0; j < set.size(); ++j) r -= w[static_cast<int>(j)] * a.col(set[j]);
  }
  Cubature c;
  for (size_t j = 0; j < set.size(); ++j) {
    c.elements.push_back(set[j]);
    c.weights.push_back(w[static_cast<int>(j)]);
  }
  c.training_error = b.norm() > 0 ? r.norm() / b.norm() : 0.0;
  return c;
}

std::shared_ptr<const ReducedBodyModel> MakeReducedBodyModel(std::shared_ptr<const FemBodyModel> full,
                                                             const Eigen::MatrixXd& modes, const Cubature& cubature,
                                                             const ReducedBodyOptions& options) {
  if (modes.rows() != 3 * full->num_nodes || modes.cols() < 1) {
    throw InputError("reduced body: " + std::to_string(modes.rows()) + " mode rows for a mesh of " +
                     std::to_string(full->num_nodes) + " nodes (3 a node, at least one mode)");
  }
  if (cubature.elements.size() != cubature.weights.size()) throw InputError("reduced body: cubature weights missing");
  for (size_t j = 0; j < cubature.elements.size(); ++j) {
    if (cubature.elements[j] < 0 || cubature.elements[j] >= full->T.rows()) {
      throw InputError("reduced body: cubature element " + std::to_string(cubature.elements[j]) + " is not a tet");
    }
    if (!(cubature.weights[j] > 0) || !std::isfinite(cubature.weights[j])) {
      throw InputError("reduced body: cubature weights must be positive");
    }
  }
  if (!(options.friction_velocity_m_s > 0) || !(options.tolerance > 0 && options.tolerance < 1) ||
      options.max_iterations < 1 || options.friction_passes < 1 || !(options.contact_stiffness_n_m >= 0)) {
    throw InputError("reduced body: invalid options");
  }
  auto model = std::make_shared<ReducedBodyModel>();
  model->full = full;
  model->modes = modes;
  model->cubature = cubature;
  model->options = options;
  model->body_rest = AboutCentre(*full, full->rest, &model->rest_centre);
  model->modes_by_node = modes;
  model->body_rest_flat.resize(3 * full->num_nodes);
  Eigen::Map<RowMatrix3>(model->body_rest_flat.data(), full->num_nodes, 3) = model->body_rest;
  for (int e : cubature.elements) model->cubature_jacobians.push_back(ShapeJacobian(*full, modes, e));
  model->mass_kg = full->mass_kg.sum();
  const int k = static_cast<int>(modes.cols());
  // W_uv = sum m Psi_i(u, :)^T Psi_i(v, :), Psi_i = [X_i, Phi_i] (3 by K + 1).
  Eigen::MatrixXd psi(3 * full->num_nodes, k + 1);
  psi.col(0) = model->body_rest_flat;
  psi.rightCols(k) = modes;
  for (int u = 0; u < 3; ++u) {
    for (int v = 0; v < 3; ++v) {
      Eigen::MatrixXd w = Eigen::MatrixXd::Zero(k + 1, k + 1);
      for (int i = 0; i < full->num_nodes; ++i) {
        w.noalias() += full->mass_kg[i] * psi.row(3 * i + u).transpose() * psi.row(3 * i + v);
      }
      model->moments[3 * u + v] = w;
    }
  }
  // The step's inertia takes the modes mass-orthonormal and free of translation.
  Eigen::MatrixXd gram = (model->moments[0] + model->moments[4] + model->moments[8]).bottomRightCorner(k, k);
  Eigen::MatrixXd shift = Eigen::MatrixXd::Zero(3, k);
  for (int i = 0; i < full->num_nodes; ++i) shift += full->mass_kg[i] * modes.middleRows<3>(3 * i);
  const double scale = std::sqrt(model->mass_kg);
  if (!((gram - Eigen::MatrixXd::Identity(k, k)).cwiseAbs().maxCoeff() < 1e-6) ||
      !(shift.cwiseAbs().maxCoeff() < 1e-6 * scale)) {
    throw InputError("reduced body: the modes must be mass-orthonormal and move the centre of mass nowhere "
                     "(as ComputePodModes makes them)");
  }
  model->rest_stiffness = Eigen::MatrixXd::Zero(k, k);
  const Mat9 c0 = StableNeoHookeanStressDerivative(full->mu_pa, full->lambda_pa, Mat3::Identity());
  for (int e = 0; e < full->T.rows(); ++e) {
    const auto G = ShapeJacobian(*full, modes, e);
    model->rest_stiffness += full->volume_m3[e] * G.transpose() * c0 * G;
  }
  const Eigen::MatrixX3i faces = BoundaryFaces(full->T.cast<int>());
  std::vector<char> on(full->num_nodes, 0);
  for (int f = 0; f < faces.rows(); ++f) {
    for (int j = 0; j < 3; ++j) on[faces(f, j)] = 1;
  }
  for (int i = 0; i < full->num_nodes; ++i) {
    if (on[i]) model->surface_nodes.push_back(i);
  }
  const double weight = model->mass_kg * full->options.gravity_m_s2.norm();
  model->contact_stiffness_n_m =
      options.contact_stiffness_n_m > 0
          ? options.contact_stiffness_n_m
          : std::max(weight, 1e-12) / (0.1 * std::max<size_t>(model->surface_nodes.size(), 1) * kDefaultSink);
  return model;
}

ReducedBody::ReducedBody(std::shared_ptr<const ReducedBodyModel> model) : model_(std::move(model)) {
  SetState(Mat3::Identity(), model_->rest_centre, Eigen::VectorXd::Zero(model_->num_modes()));
}

void ReducedBody::SetState(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& centre, const Eigen::VectorXd& shape) {
  rotation_ = rotation;
  centre_ = centre;
  shape_ = shape;
  const int n = model_->full->num_nodes;
  Eigen::VectorXd y_flat(3 * n);
  positions_.resize(n, 3);
  Place(*model_, rotation_, centre_, shape_, &y_flat, &positions_);
  velocities_ = Eigen::MatrixX3d::Zero(n, 3);
  previous_rotation_ = rotation_;
  previous_centre_ = centre_;
  previous_shape_ = shape_;
  normal_force_ = Eigen::VectorXd::Zero(static_cast<int>(model_->surface_nodes.size()));
}

void ReducedBody::SetVelocities(const Eigen::MatrixX3d& velocities) {
  if (velocities.rows() != positions_.rows()) throw InputError("reduced body: velocities of the wrong size");
  // The step before, x - h v, as the body's nearest state: exact for the
  // velocities the body can have (rigid motion and the modes).
  const FemBodyModel& full = *model_->full;
  const Eigen::MatrixX3d before = positions_ - full.options.dt_s * velocities;
  previous_shape_ = ModalCoordinates(
      full, model_->modes, LocalIn(full, model_->body_rest, before, &previous_rotation_, &previous_centre_));
  Eigen::VectorXd y_flat(3 * full.num_nodes);
  Eigen::MatrixX3d x(full.num_nodes, 3);
  Place(*model_, previous_rotation_, previous_centre_, previous_shape_, &y_flat, &x);
  velocities_ = (positions_ - x) / full.options.dt_s;
}

Eigen::MatrixX3d ReducedBody::Positions() const { return positions_; }
Eigen::MatrixX3d ReducedBody::Velocities() const { return velocities_; }
Eigen::Vector3d ReducedBody::Position(int node) const { return positions_.row(node).transpose(); }
Eigen::Vector3d ReducedBody::Velocity(int node) const { return velocities_.row(node).transpose(); }

int ReducedBody::FirstInvertedTet(int* count) const {
  const FemBodyModel& full = *model_->full;
  int first = -1, inverted = 0;
  for (int e = 0; e < full.T.rows(); ++e) {
    Mat3 ds;
    for (int a = 0; a < 3; ++a) ds.col(a) = (positions_.row(full.T(e, a + 1)) - positions_.row(full.T(e, 0))).transpose();
    if (!(ds.determinant() > 0)) {
      if (first < 0) first = e;
      ++inverted;
    }
  }
  if (count != nullptr) *count = inverted;
  return first;
}

double ReducedBody::ElasticEnergy() const {
  const FemBodyModel& full = *model_->full;
  double energy = 0;
  for (size_t j = 0; j < model_->cubature.elements.size(); ++j) {
    const int e = model_->cubature.elements[j];
    const Mat3 f = Deformation(model_->cubature_jacobians[j], shape_);
    energy += model_->cubature.weights[j] * full.volume_m3[e] * StableNeoHookeanEnergy(full.mu_pa, full.lambda_pa, f, nullptr);
  }
  return energy;
}

double ReducedBody::KineticEnergy() const {
  double energy = 0;
  for (int i = 0; i < model_->full->num_nodes; ++i) energy += 0.5 * model_->full->mass_kg[i] * velocities_.row(i).squaredNorm();
  return energy;
}

void ReducedBody::Step(const Eigen::MatrixX3d* force, const std::vector<FemTendon>* tendons) {
  const ReducedBodyModel& rm = *model_;
  const FemBodyModel& full = *rm.full;
  const FemBodyOptions& fo = full.options;
  const int n = full.num_nodes;
  const int k = rm.num_modes();
  const int dim = 6 + k;
  const double h = fo.dt_s, inv = 1 / (h * h);
  const Eigen::MatrixXd& phi = rm.modes;
  const Eigen::VectorXd q_n = shape_;
  const Mat3 r_n = rotation_, r_p = previous_rotation_;
  const Vec3 c_n = centre_;
  const double eps = rm.options.friction_velocity_m_s * h;
  const double kappa = rm.contact_stiffness_n_m;
  const double mu = fo.friction;
  const double damping = full.material.damping_s / h;
  // The inertia |x - x_n - h v_n - h^2 g|_M^2 / (2 h^2), v_n = (x_n - x_p) / h,
  // from the mass moments: with y = Psi a (a = [1; q]) in the body's frame and
  // sum m y = 0 for every shape, it is (M |c - t0|^2 + sum m |y|^2
  // - 2 (2 <R^T R_n, G(a, a_n)> - <R^T R_p, G(a, a_p)>)) / (2 h^2) up to a
  // constant, t0 = 2 c_n - c_p + h^2 g and G(a, b)_uv = a^T W_uv b =
  // sum m y_u y'_v.
  Eigen::VectorXd a_n(k + 1), a_p(k + 1);
  a_n << 1, q_n;
  a_p << 1, previous_shape_;
  std::array<Eigen::VectorXd, 9> w_n, w_p;
  for (int uv = 0; uv < 9; ++uv) {
    w_n[uv].noalias() = rm.moments[uv] * a_n;
    w_p[uv].noalias() = rm.moments[uv] * a_p;
  }
  const double y_n2 = a_n.dot(w_n[0] + w_n[4] + w_n[8]);  // sum m |y_n|^2
  const Vec3 t0 = 2 * c_n - previous_centre_ + h * h * fo.gravity_m_s2;
  const double mass = rm.mass_kg;

  // The surface nodes the ground is checked against: those near it at the
  // step's start (within 1 mm and twice the fastest node's step), or pushed
  // by it; one found below it after a solve joins them, and the step is
  // solved again. Their rest positions and modes, gathered.
  std::vector<int> candidates;
  std::vector<char> candidate(rm.surface_nodes.size(), 0);
  if (fo.ground) {
    double fastest = 0;
    for (int i : rm.surface_nodes) fastest = std::max(fastest, velocities_.row(i).norm());
    const double band = 1e-3 + 2 * h * fastest;
    for (size_t s = 0; s < rm.surface_nodes.size(); ++s) {
      if (positions_(rm.surface_nodes[s], 2) < band || normal_force_[static_cast<int>(s)] > 0) {
        candidates.push_back(static_cast<int>(s));
        candidate[s] = 1;
      }
    }
  }
  RowMatrixX contact_modes;  // the candidates' modes, node-major rows
  Eigen::VectorXd contact_rest;
  Eigen::MatrixX3d contact_start;  // x_n of each candidate
  auto gather = [&]() {
    const int count = static_cast<int>(candidates.size());
    contact_modes.resize(3 * count, k);
    contact_rest.resize(3 * count);
    contact_start.resize(count, 3);
    for (int j = 0; j < count; ++j) {
      const int i = rm.surface_nodes[candidates[j]];
      contact_modes.middleRows<3>(3 * j) = rm.modes_by_node.middleRows<3>(3 * i);
      contact_rest.segment<3>(3 * j) = rm.body_rest_flat.segment<3>(3 * i);
      contact_start.row(j) = positions_.row(i);
    }
  };
  gather();

  // The wires' anchors in the body frame, kept while the wires are the same.
  const auto& jac = rm.cubature_jacobians;
  const size_t ends = tendons != nullptr ? 2 * tendons->size() : 0;
  anchors_.resize(ends);
  for (size_t e = 0; e < ends; ++e) {
    const FemTendon& t = (*tendons)[e / 2];
    const std::vector<int>& nodes = e % 2 == 0 ? t.nodes_a : t.nodes_b;
    const std::vector<double>& weights = e % 2 == 0 ? t.weights_a : t.weights_b;
    Anchor& a = anchors_[e];
    if (a.nodes == nodes && a.weights == weights && a.modes.cols() == k) continue;
    a.nodes = nodes;
    a.weights = weights;
    a.rest.setZero();
    a.modes = Eigen::Matrix<double, 3, Eigen::Dynamic>::Zero(3, k);
    for (size_t j = 0; j < nodes.size(); ++j) {
      a.rest += weights[j] * rm.body_rest.row(nodes[j]).transpose();
      a.modes += weights[j] * rm.modes_by_node.middleRows<3>(3 * nodes[j]);
    }
  }

  // What an evaluation leaves for the convergence test: the inertia's mass
  // moments at the point, S = G(a, a) and the mixed moments sum m y x Phi_k.
  Mat3 second = Mat3::Zero();
  Eigen::Matrix<double, 3, Eigen::Dynamic> mixed(3, k);
  double moved2 = 0;  // sum m |x - x_n|^2
  Eigen::VectorXd y_all(3 * n);
  Eigen::MatrixX3d x_all(n, 3);
  RowMatrixX stacked;  // the ground's Hessian rows
  // The potential at (r, c, q); gradient and Hessian in (dc, dtheta, dq) when asked.
  auto potential = [&](const Mat3& r, const Vec3& c, const Eigen::VectorXd& q, Eigen::VectorXd* grad,
                       Eigen::MatrixXd* hess) {
    Eigen::VectorXd a(k + 1);
    a << 1, q;
    std::array<Eigen::VectorXd, 9> v;
    Mat3 g_n, g_p;
    for (int uv = 0; uv < 9; ++uv) {
      v[uv].noalias() = rm.moments[uv] * a;
      second(uv / 3, uv % 3) = a.dot(v[uv]);
      g_n(uv / 3, uv % 3) = a.dot(w_n[uv]);
      g_p(uv / 3, uv % 3) = a.dot(w_p[uv]);
    }
    const Mat3 m_n = r.transpose() * r_n, m_p = r.transpose() * r_p;
    const Vec3 d = c - t0;
    const double y2 = second.trace();
    double energy = 0.5 * inv * (mass * d.squaredNorm() + y2 - 2 * (2 * m_n.cwiseProduct(g_n).sum() -
                                                                     m_p.cwiseProduct(g_p).sum()));
    moved2 = mass * (c - c_n).squaredNorm() + y2 + y_n2 - 2 * m_n.cwiseProduct(g_n).sum();
    for (int j = 0; j < k; ++j) {
      mixed(0, j) = v[7][j + 1] - v[5][j + 1];  // sum m (y_1 Phi_2 - y_2 Phi_1), v[uv][j+1] = sum m Phi_j,u y_v
      mixed(1, j) = v[2][j + 1] - v[6][j + 1];
      mixed(2, j) = v[3][j + 1] - v[1][j + 1];
    }
    Vec3 g_c = Vec3::Zero(), g_theta = Vec3::Zero();
    Eigen::VectorXd g_q = Eigen::VectorXd::Zero(k);
    if (grad != nullptr) {
      g_c = mass * inv * d;
      auto axial = [](const Mat3& m) { return Vec3(m(2, 1) - m(1, 2), m(0, 2) - m(2, 0), m(1, 0) - m(0, 1)); };
      g_theta = inv * (2 * axial(g_n * m_n.transpose()) - axial(g_p * m_p.transpose()));
      Eigen::VectorXd ga = v[0] + v[4] + v[8];
      for (int uv = 0; uv < 9; ++uv) ga -= 2 * m_n(uv / 3, uv % 3) * w_n[uv] - m_p(uv / 3, uv % 3) * w_p[uv];
      g_q = inv * ga.tail(k);
    }
    // Node-wise forces: every node for an applied force, else the ground's candidates.
    auto node_terms = [&](const Eigen::VectorXd& ys, const auto& modes, const RowMatrix3& p) {
      // p's row j is dE/dx of node j (world); into (c, theta, q).
      const Eigen::Map<const RowMatrix3> y(ys.data(), p.rows(), 3);
      RowMatrix3 local = p * r;  // row j: (R^T p_j)^T
      g_c += p.colwise().sum().transpose();
      for (int j = 0; j < p.rows(); ++j) g_theta += y.row(j).transpose().cross(local.row(j).transpose());
      const Eigen::Map<const Eigen::VectorXd> flat(local.data(), local.size());
      g_q.noalias() += modes.transpose() * flat;
    };
    if (force != nullptr) {
      y_all.noalias() = rm.body_rest_flat + phi * q;
      const Eigen::Map<const RowMatrix3> y(y_all.data(), n, 3);
      x_all.noalias() = y * r.transpose();
      x_all.rowwise() += c.transpose();
      energy -= x_all.cwiseProduct(*force).sum();
      if (grad != nullptr) node_terms(y_all, phi, RowMatrix3(-*force));
    }
    // The ground: a penalty below z = 0 and friction on the slide, as rows
    // L^T J_i of the stacked Gauss-Newton term sum J_i^T H_i J_i.
    const int count = static_cast<int>(candidates.size());
    int rows = 0;
    if (hess != nullptr) stacked.resize(3 * count, dim);
    if (count > 0) {
      Eigen::VectorXd yc = contact_rest;
      yc.noalias() += contact_modes * q;
      const Eigen::Map<const RowMatrix3> y(yc.data(), count, 3);
      Eigen::MatrixX3d xc = y * r.transpose();
      xc.rowwise() += c.transpose();
      RowMatrix3 p = RowMatrix3::Zero(count, 3);
      for (int j = 0; j < count; ++j) {
        const int s = candidates[j];
        const double z = xc(j, 2);
        const bool pushed = z < 0;
        if (pushed) {
          energy += 0.5 * kappa * z * z;
          p(j, 2) += kappa * z;
        }
        const double normal = normal_force_[s];
        const bool rubs = normal > 0 && mu > 0;
        // The friction's Hessian in the plane: scale f1'(y) along the slide,
        // scale f1(y) / y across it (both >= 0), as two weighted directions.
        Eigen::Vector2d along(1, 0);
        double w_along = 0, w_across = 0;
        if (rubs) {
          const Eigen::Vector2d u(xc(j, 0) - contact_start(j, 0), xc(j, 1) - contact_start(j, 1));
          const double slide = u.norm();
          const double scale = mu * normal;
          energy += scale * F0(slide, eps);
          const double f1y = F1OverY(slide, eps);
          p(j, 0) += scale * f1y * u.x();
          p(j, 1) += scale * f1y * u.y();
          w_across = scale * f1y;
          w_along = slide > 1e-300 ? scale * F1Prime(slide, eps) : w_across;
          if (slide > 1e-300) along = u / slide;
        }
        if (hess != nullptr && (pushed || rubs)) {
          // sqrt(w) n^T J_j for a world direction n: [n, y_j x R^T n, (R^T n)^T Phi_j].
          const Vec3 yj = y.row(j).transpose();
          auto row = [&](const Vec3& dir, double weight) {
            const Vec3 body = r.transpose() * dir;
            auto out = stacked.row(rows++);
            out.head<3>() = weight * dir.transpose();
            out.segment<3>(3) = weight * yj.cross(body).transpose();
            out.tail(k) = weight * (body.x() * contact_modes.row(3 * j) + body.y() * contact_modes.row(3 * j + 1) +
                                    body.z() * contact_modes.row(3 * j + 2));
          };
          if (pushed) row(Vec3::UnitZ(), std::sqrt(kappa));
          if (rubs) {
            if (w_along > 0) row(Vec3(along.x(), along.y(), 0), std::sqrt(w_along));
            if (w_across > 0) row(Vec3(-along.y(), along.x(), 0), std::sqrt(w_across));
          }
        }
      }
      if (grad != nullptr) node_terms(yc, contact_modes, p);
    }
    // Elastic, on the cubature; damping on the rest stiffness.
    for (size_t j = 0; j < jac.size(); ++j) {
      const int e = rm.cubature.elements[j];
      const double scale = rm.cubature.weights[j] * full.volume_m3[e];
      Mat3 stress;
      energy += scale * StableNeoHookeanEnergy(full.mu_pa, full.lambda_pa, Deformation(jac[j], q), &stress);
      if (grad != nullptr) g_q.noalias() += scale * jac[j].transpose() * Eigen::Map<const Vec9>(stress.data());
    }
    const Eigen::VectorXd dq = q - q_n;
    const Eigen::VectorXd kdq = rm.rest_stiffness * dq;
    energy += 0.5 * damping * dq.dot(kdq);
    if (grad != nullptr) g_q += damping * kdq;
    // Wires: d = R (b - a), both anchors in the body frame.
    Eigen::VectorXd g_wire = Eigen::VectorXd::Zero(dim);
    Eigen::MatrixXd h_wire = Eigen::MatrixXd::Zero(dim, dim);
    for (size_t w = 0; w < ends / 2; ++w) {
      const FemTendon& t = (*tendons)[w];
      const Anchor& from = anchors_[2 * w];
      const Anchor& to = anchors_[2 * w + 1];
      const Vec3 local = to.rest - from.rest + (to.modes - from.modes) * q;
      const Vec3 dw = r * local;
      const double length = dw.norm();
      energy += TendonEnergy(t, length);
      const double tension = t.Tension(length);
      if (tension <= 0 || length <= 0) continue;
      const Vec3 u = dw / length;
      Eigen::Matrix<double, 3, Eigen::Dynamic> jd = Eigen::Matrix<double, 3, Eigen::Dynamic>::Zero(3, dim);
      jd.middleCols<3>(3) = -r * Cross(local);
      jd.rightCols(k) = r * (to.modes - from.modes);
      g_wire += jd.transpose() * (tension * u);
      if (hess != nullptr) {
        const double slope = length - t.rest_length_m < t.max_tension_n / t.stiffness_n_m ? t.stiffness_n_m : 0.0;
        const Mat3 hd = slope * u * u.transpose() + tension / length * (Mat3::Identity() - u * u.transpose());
        h_wire += jd.transpose() * hd * jd;
      }
    }
    if (grad != nullptr) {
      grad->resize(dim);
      grad->head<3>() = g_c;
      grad->segment<3>(3) = g_theta;
      grad->tail(k) = g_q;
      *grad += g_wire;
    }
    if (hess != nullptr) {
      // The inertia's Gauss-Newton part sum m J_i^T J_i / h^2, J_i = [I, -R [y_i]x, R Phi_i]:
      // translation decouples (sum m y = 0), the modes are mass-orthonormal.
      hess->setZero(dim, dim);
      hess->topLeftCorner<3, 3>() = mass * inv * Mat3::Identity();
      hess->block<3, 3>(3, 3) = (second.trace() * Mat3::Identity() - second) * inv;
      hess->block(3, 6, 3, k) = mixed * inv;
      hess->block(6, 3, k, 3) = mixed.transpose() * inv;
      hess->bottomRightCorner(k, k) = Eigen::MatrixXd::Identity(k, k) * inv + (1 + damping) * rm.rest_stiffness;
      if (rows > 0) {
        Eigen::MatrixXd contact = Eigen::MatrixXd::Zero(dim, dim);
        contact.selfadjointView<Eigen::Lower>().rankUpdate(stacked.topRows(rows).transpose());
        *hess += contact.selfadjointView<Eigen::Lower>();
      }
      *hess += h_wire;
    }
    return energy;
  };

  // The solve starts from the last step's motion continued (5.8 Newton
  // iterations a step on the caterpillar's held-out wave, against 11.8 from
  // the step's start; the same answers).
  centre_ = 2 * c_n - previous_centre_;
  shape_ = 2 * q_n - previous_shape_;
  rotation_ = r_n * (r_p.transpose() * r_n);
  const double floor2 = mass * std::pow(1e-7 * full.mean_edge_m, 2);
  const double tolerance2 = rm.options.tolerance * rm.options.tolerance;
  Eigen::VectorXd y_flat(3 * n);
  Eigen::MatrixX3d x(n, 3);
  int iterations = 0, extra_passes = 0;
  for (int pass = 0; pass < rm.options.friction_passes; ++pass) {
    for (int it = 0; it < rm.options.max_iterations; ++it) {
      Eigen::VectorXd grad;
      Eigen::MatrixXd hess;
      const double e0 = potential(rotation_, centre_, shape_, &grad, &hess);
      ++iterations;
      const Eigen::VectorXd delta = -hess.ldlt().solve(grad);
      if (!delta.allFinite()) break;
      // The correction's and the step's mass-weighted motion, sum m |dx|^2.
      const Vec3 dtheta = delta.segment<3>(3);
      const double move2 = mass * delta.head<3>().squaredNorm() +
                           dtheta.dot((second.trace() * Mat3::Identity() - second) * dtheta) +
                           2 * dtheta.dot(mixed * delta.tail(k)) + delta.tail(k).squaredNorm();
      const double moved = moved2;
      const double slope = grad.dot(delta);
      double alpha = 1;
      for (int halving = 0; halving < 30; ++halving, alpha *= 0.5) {
        const Mat3 r = rotation_ * Exp(alpha * dtheta);
        const Vec3 c = centre_ + alpha * delta.head<3>();
        const Eigen::VectorXd q = shape_ + alpha * delta.tail(k);
        if (potential(r, c, q, nullptr, nullptr) <= e0 + 1e-4 * alpha * slope) {
          rotation_ = r;
          centre_ = c;
          shape_ = q;
          break;
        }
      }
      if (move2 <= std::max(tolerance2 * moved, floor2)) break;
    }
    // The normal forces of this solve, for the friction of the next.
    Place(rm, rotation_, centre_, shape_, &y_flat, &x);
    bool changed = false, missed = false;
    for (size_t s = 0; s < rm.surface_nodes.size(); ++s) {
      const double normal = fo.ground ? kappa * std::max(-x(rm.surface_nodes[s], 2), 0.0) : 0.0;
      if (normal > 0 && !candidate[s]) {
        candidates.push_back(static_cast<int>(s));
        candidate[s] = 1;
        missed = true;
      }
      changed = changed || (normal > 0) != (normal_force_[static_cast<int>(s)] > 0);
      normal_force_[static_cast<int>(s)] = normal;
    }
    if (missed) gather();
    if (missed && pass + 1 == rm.options.friction_passes && extra_passes < 4) {
      ++extra_passes;
      --pass;  // the ground missed a node: solve again with it
      continue;
    }
    if (!changed && !missed && pass > 0) break;
  }
  // Re-orthonormalise the rotation against drift.
  const Eigen::JacobiSVD<Mat3> svd(rotation_, Eigen::ComputeFullU | Eigen::ComputeFullV);
  rotation_ = svd.matrixU() * svd.matrixV().transpose();
  previous_rotation_ = r_n;
  previous_centre_ = c_n;
  previous_shape_ = q_n;
  Place(rm, rotation_, centre_, shape_, &y_flat, &x);
  velocities_ = (x - positions_) / h;
  positions_ = x;
  last_iterations_ = iterations;
  total_iterations_ += iterations;
  ++steps_;
}

}  // namespace softlab
