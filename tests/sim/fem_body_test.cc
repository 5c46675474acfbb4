// softlab's FEM body (sim/fem_body.h) against theory, against a converged
// Newton solve and against Bullet's FEM body: the energy's derivatives, the
// hanging sheet, one step, Coulomb friction on a slope, a body resting on the
// ground, momentum and energy in free flight, and bad input.

#include "softlab/sim/fem_body.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <functional>

#include "common/input_error.h"
#include "softlab/sim/elasticity.h"
#include "softlab/sim/stretch.h"

namespace softlab {
namespace {

// Finite differences of the energy density against the analytic stress and
// of the stress against its derivative (central, step 1e-6).
constexpr double kDerivativeTolerance = 1e-6;
// The paper's sheet: linear bar theory (issue: 2%) and Bullet's fem body on
// the same mesh, masses and clamp (issue: 1%).
constexpr double kTheoryTolerance = 0.02;
constexpr double kBulletTolerance = 0.01;
// One step against a converged Newton solve, relative to the step's displacement.
constexpr double kNewtonTolerance = 0.01;
// Sliding down a slope: the Coulomb acceleration g (sin t - mu cos t).
constexpr double kSlideTolerance = 0.02;
// ... and its change from the default solver tolerance to a hundredth of it.
constexpr double kSlideToleranceBias = 2e-3;
// A wire squeezing a cube: the series-spring shortening (the coarse mesh
// and a load spread by mass, not uniform) and its change with the step.
constexpr double kTendonTolerance = 0.05;
constexpr double kTendonStepTolerance = 1e-3;

void ExpectInputError(const std::function<void()>& call, const std::string& part) {
  const std::string message = testing::InputErrorOf(call);
  EXPECT_NE(message.find(part), std::string::npos) << "message: '" << message << "', expected: '" << part << "'";
}

Eigen::Matrix3d SomeDeformation(double scale) {
  Eigen::Matrix3d f;
  f << 1.1, 0.2, -0.1, 0.05, 0.9, 0.15, -0.2, 0.1, 1.2;
  return Eigen::Matrix3d::Identity() + scale * (f - Eigen::Matrix3d::Identity());
}

TEST(StableNeoHookeanTest, StressIsTheGradientOfTheEnergyAndVanishesAtRest) {
  const LameParameters p = BulletNeoHookeanParameters(69e3, 0.45);
  Eigen::Matrix3d stress;
  EXPECT_NEAR(StableNeoHookeanEnergy(p.mu_pa, p.lambda_pa, Eigen::Matrix3d::Identity(), &stress), 0.0, 1e-9);
  EXPECT_LT(stress.norm(), 1e-9 * p.mu_pa);
  // A general deformation, and an inverted one (det F < 0).
  for (double scale : {1.0, -0.6}) {
    const Eigen::Matrix3d f = scale > 0 ? SomeDeformation(1.0) : SomeDeformation(1.0) * Eigen::Vector3d(1, 1, -1).asDiagonal();
    StableNeoHookeanEnergy(p.mu_pa, p.lambda_pa, f, &stress);
    for (int k = 0; k < 9; ++k) {
      Eigen::Matrix3d up = f, down = f;
      up.data()[k] += 1e-6;
      down.data()[k] -= 1e-6;
      const double numeric = (StableNeoHookeanEnergy(p.mu_pa, p.lambda_pa, up, nullptr) -
                              StableNeoHookeanEnergy(p.mu_pa, p.lambda_pa, down, nullptr)) / 2e-6;
      EXPECT_NEAR(numeric, stress.data()[k], kDerivativeTolerance * p.lambda_pa) << "entry " << k;
    }
  }
}

TEST(StableNeoHookeanTest, StressDerivativeIsTheGradientOfTheStress) {
  const LameParameters p = BulletNeoHookeanParameters(69e3, 0.45);
  const Eigen::Matrix3d f = SomeDeformation(0.8);
  const Eigen::Matrix<double, 9, 9> d = StableNeoHookeanStressDerivative(p.mu_pa, p.lambda_pa, f);
  for (int k = 0; k < 9; ++k) {
    Eigen::Matrix3d up = f, down = f, p_up, p_down;
    up.data()[k] += 1e-6;
    down.data()[k] -= 1e-6;
    StableNeoHookeanEnergy(p.mu_pa, p.lambda_pa, up, &p_up);
    StableNeoHookeanEnergy(p.mu_pa, p.lambda_pa, down, &p_down);
    const Eigen::Matrix3d numeric = (p_up - p_down) / 2e-6;
    for (int i = 0; i < 9; ++i) EXPECT_NEAR(d(i, k), numeric.data()[i], kDerivativeTolerance * p.lambda_pa);
  }
}

StretchOptions PaperSheet(StretchModel model) {
  StretchOptions o;
  o.model = model;
  o.youngs_modulus_pa = 69e3;
  o.poisson_ratio = 0.45;
  o.stop_when_settled = true;
  o.duration_s = 5.0;
  return o;
}

TEST(FemBodyTest, PaperSheetMatchesLinearTheoryAndBulletFem) {
  const StretchResult own = RunStretch(PaperSheet(StretchModel::kSoftlabFem));
  const StretchResult bullet = RunStretch(PaperSheet(StretchModel::kFem));
  ASSERT_TRUE(own.summary.settled) << own.summary.BriefReport();
  ASSERT_TRUE(bullet.summary.settled) << bullet.summary.BriefReport();
  EXPECT_NEAR(own.summary.elongation_m / own.summary.analytic_elongation_m, 1.0, kTheoryTolerance)
      << own.summary.BriefReport();
  EXPECT_NEAR(own.summary.elongation_m / bullet.summary.elongation_m, 1.0, kBulletTolerance)
      << own.summary.BriefReport() << "\n" << bullet.summary.BriefReport();
}

TEST(FemBodyTest, PaperSheetDynamicsFollowBulletFem) {
  // Figure 6: released from rest, the sheet overshoots and settles.
  StretchOptions o = PaperSheet(StretchModel::kSoftlabFem);
  o.stop_when_settled = false;
  o.duration_s = 1.0;
  o.dt_s = 0.002;
  const StretchResult own = RunStretch(o);
  o.model = StretchModel::kFem;
  const StretchResult bullet = RunStretch(o);
  const double elongation = bullet.summary.elongation_m;
  EXPECT_NEAR(own.summary.overshoot_m / elongation, bullet.summary.overshoot_m / elongation, 0.05);
  EXPECT_NEAR(own.summary.settle_time_s, bullet.summary.settle_time_s, 0.1);
  // The whole curve, relative to the elongation.
  double worst = 0.0;
  for (size_t k = 0; k < own.curve.length_m.size(); ++k) {
    worst = std::max(worst, std::abs(own.curve.length_m[k] - bullet.curve.length_m[k]) / elongation);
  }
  EXPECT_LT(worst, 0.05);
}

// A cube of `edge_m` on cells^3 cells, resting on z = 0.
TetMesh Cube(double edge_m, int cells) {
  return MakeBoxTetMesh(edge_m, edge_m, edge_m, BoxCells{cells, cells, cells});
}

std::shared_ptr<const FemBodyModel> CubeModel(const FemBodyOptions& options, const FemMaterial& material,
                                              double edge_m = 0.02, int cells = 3) {
  TetMesh mesh = Cube(edge_m, cells);
  mesh.V.col(2).array() -= mesh.V.col(2).minCoeff();
  return MakeFemBodyModel(mesh, LumpedNodeMasses(mesh, 1070.0), {}, material, options);
}

TEST(FemBodyTest, OneStepFromAStretchedRotatedStateMatchesConvergedNewton) {
  FemBodyOptions options;
  options.dt_s = 0.005;
  options.gravity_m_s2.setZero();
  const FemMaterial material{169e3, 0.45, 0.005};
  const auto model = CubeModel(options, material);
  // Stretched 20% along x, squeezed along z, rotated 40 degrees about a tilted
  // axis, moving and spinning.
  const Eigen::Matrix3d rotation = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const Eigen::Matrix3d stretch = Eigen::Vector3d(1.2, 1.0, 0.9).asDiagonal();
  Eigen::MatrixX3d x = model->rest * (rotation * stretch).transpose();
  Eigen::MatrixX3d v(x.rows(), 3);
  for (int i = 0; i < x.rows(); ++i) v.row(i) = Eigen::Vector3d(0.1, 0, 0).cross(x.row(i).transpose()).transpose();
  FemBody fast(model), reference(model);
  fast.SetState(x, v);
  reference.SetState(x, v);
  fast.Step();
  reference.StepNewton(1e-10);
  const double moved = (reference.Positions() - x).cwiseAbs().maxCoeff();
  const double error = (fast.Positions() - reference.Positions()).cwiseAbs().maxCoeff();
  EXPECT_LT(error, kNewtonTolerance * moved) << "moved " << moved << " m, " << fast.last_step().iterations
                                             << " iterations";
  EXPECT_TRUE(fast.last_step().converged);
}

// A block on a slope of `angle_rad`: the ground stays z = 0 and gravity tilts.
struct Slope {
  double start_x{0}, end_x{0}, mid_x{0};
  long unconverged{0};
};

Slope SlideOnSlope(double angle_rad, double friction, double seconds, double dt_s,
                   double tolerance = FemBodyOptions().tolerance) {
  FemBodyOptions options;
  options.tolerance = tolerance;
  options.dt_s = dt_s;
  options.ground = true;
  options.friction = friction;
  options.gravity_m_s2 = 9.80665 * Eigen::Vector3d(std::sin(angle_rad), 0, -std::cos(angle_rad));
  const auto model = CubeModel(options, FemMaterial{169e3, 0.45, 0.005});
  FemBody body(model);
  auto mean_x = [&] { return body.Positions().col(0).mean(); };
  Slope s;
  s.start_x = mean_x();
  const long steps = std::lround(seconds / dt_s);
  for (long k = 0; k < steps; ++k) {
    body.Step();
    if (k + 1 == steps / 2) s.mid_x = mean_x();
  }
  s.end_x = mean_x();
  s.unconverged = body.totals().unconverged;
  return s;
}

TEST(FemBodyTest, BlockOnASlopeSticksBelowTheFrictionAngle) {
  const double mu = 0.5;  // friction angle 26.6 degrees
  // Up to 75% of the friction angle. Nearer it (25 degrees) the block creeps
  // (83 um in 0.5 s, measured): the nodes of its lifting back edge switch
  // between sticking and sliding a step late.
  for (double angle_deg : {10.0, 15.0, 20.0}) {
    const Slope s = SlideOnSlope(angle_deg * M_PI / 180, mu, 1.0, 0.005);
    // The block shears a little as it takes the load, then holds still.
    EXPECT_LT(std::abs(s.end_x - s.mid_x), 1e-7) << angle_deg << " degrees";
    EXPECT_EQ(s.unconverged, 0);
  }
}

TEST(FemBodyTest, BlockOnASlopeSlidesAboveItWithTheCoulombAcceleration) {
  const double mu = 0.5, angle = 35.0 * M_PI / 180;
  const double theory = 9.80665 * (std::sin(angle) - mu * std::cos(angle));
  // The acceleration from the second difference of the positions at 0.3,
  // 0.6 and 0.9 s (after the start, where the ground's push first builds up).
  auto acceleration = [&](double friction, double tolerance) {
    const double x1 = SlideOnSlope(angle, friction, 0.3, 0.002, tolerance).end_x;
    const double x2 = SlideOnSlope(angle, friction, 0.6, 0.002, tolerance).end_x;
    const double x3 = SlideOnSlope(angle, friction, 0.9, 0.002, tolerance).end_x;
    return (x3 - 2.0 * x2 + x1) / (0.3 * 0.3);
  };
  const double tolerance = FemBodyOptions().tolerance;
  const double a = acceleration(mu, tolerance);
  EXPECT_NEAR(a / theory, 1.0, kSlideTolerance) << "a = " << a << " m/s^2, theory " << theory;
  // Frictionless: g sin t.
  const double a_free = acceleration(0.0, tolerance);
  EXPECT_NEAR(a_free / (9.80665 * std::sin(angle)), 1.0, kSlideTolerance) << "a = " << a_free << " m/s^2";
  // The solver's tolerance does not bias the slide: a tolerance relative to
  // the step's whole displacement (mostly h v here) once let every step stop
  // short by a share of v h, an error of tolerance x v / h in the
  // acceleration (+11.6% at 1e-3); relative to the forces' part of the
  // displacement the error is a share of the acceleration itself.
  const double a_tight = acceleration(mu, 1e-2 * tolerance);
  EXPECT_NEAR(a / a_tight, 1.0, kSlideToleranceBias) << "a = " << a << " m/s^2 at the default tolerance, "
                                                     << a_tight << " m/s^2 at a hundredth of it";
}

TEST(FemBodyTest, RestingBodySagsByItsSelfWeightAndStaysPut) {
  for (double dt_s : {0.005, 0.010}) {
   for (double friction : {0.0, 0.8}) {
    FemBodyOptions options;
    options.dt_s = dt_s;
    options.ground = true;
    options.friction = friction;
    const double edge = 0.02, youngs = 20e3;
    const auto model = CubeModel(options, FemMaterial{youngs, 0.45, 0.005}, edge, 4);
    FemBody body(model);
    const Eigen::MatrixX3d rest = body.Positions();
    const long settle = std::lround(1.0 / dt_s), hold = std::lround(9.0 / dt_s);
    for (long k = 0; k < settle; ++k) body.Step();
    const Eigen::MatrixX3d settled = body.Positions();
    double fastest = 0.0;
    for (long k = 0; k < hold; ++k) {
      body.Step();
      fastest = std::max(fastest, body.Velocities().cwiseAbs().maxCoeff());
    }
    // Uniaxial self-weight: the top sinks rho g H^2 / (2 E) on a frictionless
    // ground (5%: the mesh); a base held by friction cannot widen, and the
    // block is stiffer (measured: 19% less sag at nu = 0.45).
    const double theory = 1070.0 * 9.80665 * edge * edge / (2 * youngs);
    double top_sag = 0.0;
    int top = 0;
    for (int i = 0; i < rest.rows(); ++i) {
      if (rest(i, 2) > edge - 1e-9) {
        top_sag += rest(i, 2) - settled(i, 2);
        ++top;
      }
    }
    top_sag /= top;
    if (friction == 0) {
      EXPECT_NEAR(top_sag / theory, 1.0, 0.05) << "dt " << dt_s << ": sag " << top_sag << " m, theory " << theory;
    } else {
      EXPECT_NEAR(top_sag / theory, 0.81, 0.05) << "dt " << dt_s << ": sag " << top_sag << " m, theory " << theory;
    }
    EXPECT_LT((body.Positions() - settled).cwiseAbs().maxCoeff(), 1e-7) << "dt " << dt_s << ", friction " << friction << ": crept";
    EXPECT_LT(fastest, 1e-5) << "dt " << dt_s << ", friction " << friction << ": jitter";
    EXPECT_EQ(body.totals().unconverged, 0);
   }
  }
}

// A wire from the bottom face of a free cube to its top, shorter than the
// cube, squeezes it until the wire's spring tension k (L - rest) equals the
// cube's uniaxial stiffness E a times the shortening s:
// s = k (L0 - rest) / (E a + k), a the edge. The wire is in the implicit step, so the
// cube comes to rest (no switching) at the same length whatever the step.
TEST(FemBodyTest, TendonSqueezesACubeToTheSeriesSpringLengthAtAnyStep) {
  const double edge = 0.02, youngs = 20e3, k = 400.0, slack = 2e-4;
  std::vector<double> lengths;
  double initial = 0;
  for (double dt_s : {0.005, 0.001}) {
    FemBodyOptions options;
    options.dt_s = dt_s;
    options.gravity_m_s2.setZero();
    const auto model = CubeModel(options, FemMaterial{youngs, 0.45, 0.005}, edge, 3);
    FemTendon wire;
    double bottom = 0, top = 0;
    for (int i = 0; i < model->num_nodes; ++i) {
      const double z = model->rest(i, 2);
      if (z < 1e-9) {
        wire.nodes_a.push_back(i);
        wire.weights_a.push_back(model->mass_kg[i]);
        bottom += model->mass_kg[i];
      } else if (z > edge - 1e-9) {
        wire.nodes_b.push_back(i);
        wire.weights_b.push_back(model->mass_kg[i]);
        top += model->mass_kg[i];
      }
    }
    for (double& w : wire.weights_a) w /= bottom;
    for (double& w : wire.weights_b) w /= top;
    wire.max_tension_n = 1.0;
    wire.stiffness_n_m = k;
    FemBody body(model);
    auto length = [&] {
      const Eigen::MatrixX3d x = body.Positions();
      Eigen::Vector3d a = Eigen::Vector3d::Zero(), b = Eigen::Vector3d::Zero();
      for (size_t i = 0; i < wire.nodes_a.size(); ++i) a += wire.weights_a[i] * x.row(wire.nodes_a[i]).transpose();
      for (size_t i = 0; i < wire.nodes_b.size(); ++i) b += wire.weights_b[i] * x.row(wire.nodes_b[i]).transpose();
      return (b - a).norm();
    };
    const long steps = std::lround(2.0 / dt_s);
    // The centroids are not quite above each other (the lumped masses of
    // the mesh are not symmetric): the wire runs a little slanted.
    initial = length();
    wire.rest_length_m = initial - slack;
    const std::vector<FemTendon> wires = {wire};
    double settled = 0;
    for (long s = 0; s < steps; ++s) {
      body.Step(nullptr, &wires);
      if (s + 1 == steps / 2) settled = length();
    }
    EXPECT_LT(std::abs(length() - settled), 1e-9) << "dt " << dt_s << ": still changing";
    EXPECT_EQ(body.totals().unconverged, 0);
    lengths.push_back(length());
  }
  const double shortening = k * slack / (youngs * edge + k);
  for (double l : lengths) {
    EXPECT_NEAR((initial - l) / shortening, 1.0, kTendonTolerance) << "length " << l << " m, from " << initial;
  }
  EXPECT_NEAR(lengths[0], lengths[1], kTendonStepTolerance * shortening);
}

Eigen::Vector3d LinearMomentum(const FemBody& body) {
  const Eigen::MatrixX3d v = body.Velocities();
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  for (int i = 0; i < v.rows(); ++i) p += body.model().mass_kg[i] * v.row(i).transpose();
  return p;
}

Eigen::Vector3d AngularMomentum(const FemBody& body) {
  const Eigen::MatrixX3d x = body.Positions(), v = body.Velocities();
  Eigen::Vector3d l = Eigen::Vector3d::Zero();
  for (int i = 0; i < v.rows(); ++i) {
    l += body.model().mass_kg[i] * x.row(i).transpose().cross(v.row(i).transpose());
  }
  return l;
}

// A squeezed, spinning, drifting cube in free flight.
FemBody* Launch(FemBody* body) {
  const Eigen::MatrixX3d rest = body->model().rest;
  const Eigen::Matrix3d squeeze = Eigen::Vector3d(1.15, 0.95, 0.9).asDiagonal();
  Eigen::MatrixX3d x = rest * squeeze, v(rest.rows(), 3);
  for (int i = 0; i < rest.rows(); ++i) {
    v.row(i) = (Eigen::Vector3d(0.05, -0.02, 0.01) + Eigen::Vector3d(2.0, 1.0, 3.0).cross(x.row(i).transpose())).transpose();
  }
  body->SetState(x, v);
  return body;
}

TEST(FemBodyTest, FreeFlightConservesLinearMomentumAndInternalForcesExertNoTorque) {
  FemBodyOptions options;
  options.gravity_m_s2.setZero();
  options.dt_s = 0.002;
  options.tolerance = 1e-10;  // the torque left is the solve's residual (its floor: 1e-7 of an edge)
  FemBody body(CubeModel(options, FemMaterial{169e3, 0.45, 0.0}));
  Launch(&body);
  const Eigen::Vector3d p0 = LinearMomentum(body), l0 = AngularMomentum(body);
  double worst_torque = 0.0;
  for (int s = 0; s < 100; ++s) {
    const Eigen::MatrixX3d v0 = body.Velocities();
    body.Step();
    ASSERT_LT((LinearMomentum(body) - p0).norm(), 1e-9 * p0.norm()) << "step " << s;
    // M (v1 - v0) / h is the elastic force at the new positions: its torque
    // about them vanishes (the energy is rotation invariant).
    const Eigen::MatrixX3d x = body.Positions(), dv = body.Velocities() - v0;
    Eigen::Vector3d torque = Eigen::Vector3d::Zero();
    for (int i = 0; i < x.rows(); ++i) {
      torque += body.model().mass_kg[i] * x.row(i).transpose().cross(dv.row(i).transpose());
    }
    worst_torque = std::max(worst_torque, torque.norm() / l0.norm());
  }
  EXPECT_LT(worst_torque, 1e-5);
}

TEST(FemBodyTest, BackwardEulerLosesAngularMomentumAtFirstOrderInTheStep) {
  // A slow rigid spin of the body at rest shape: each step loses a fraction
  // (h w)^2 of it, so the loss over a fixed time halves with the step.
  FemBodyOptions options;
  options.gravity_m_s2.setZero();
  options.tolerance = 1e-10;
  double loss[2];
  const double dt[2] = {0.004, 0.002};
  for (int k = 0; k < 2; ++k) {
    options.dt_s = dt[k];
    FemBody body(CubeModel(options, FemMaterial{169e3, 0.45, 0.0}));
    const Eigen::MatrixX3d x = body.model().rest;
    Eigen::MatrixX3d v(x.rows(), 3);
    for (int i = 0; i < x.rows(); ++i) v.row(i) = Eigen::Vector3d(0, 0, 2.0).cross(x.row(i).transpose()).transpose();
    body.SetState(x, v);
    const Eigen::Vector3d l0 = AngularMomentum(body);
    for (long s = 0; s < std::lround(0.4 / dt[k]); ++s) body.Step();
    loss[k] = (l0 - AngularMomentum(body)).norm() / l0.norm();
  }
  EXPECT_NEAR(loss[0] / loss[1], 2.0, 0.1);
  EXPECT_NEAR(loss[0], 0.4 / 0.004 * std::pow(0.004 * 2.0, 2), 0.2 * loss[0]);
}

TEST(FemBodyTest, DampedEnergyNeverRises) {
  FemBodyOptions options;
  options.gravity_m_s2.setZero();
  options.dt_s = 0.002;
  FemBody body(CubeModel(options, FemMaterial{169e3, 0.45, 0.005}));
  Launch(&body);
  double energy = body.TotalEnergy();
  const double start = energy;
  for (int s = 0; s < 200; ++s) {
    body.Step();
    const double now = body.TotalEnergy();
    ASSERT_LE(now, energy + 1e-9 * start) << "step " << s;
    energy = now;
  }
  EXPECT_LT(energy, start);
}

TEST(FemBodyTest, SameInputsGiveBitIdenticalRuns) {
  FemBodyOptions options;
  options.ground = true;
  const auto model = CubeModel(options, FemMaterial{50e3, 0.45, 0.005});
  FemBody a(model), b(model);
  Eigen::MatrixX3d push = Eigen::MatrixX3d::Zero(model->num_nodes, 3);
  push.col(0).setConstant(1e-3);
  for (int s = 0; s < 100; ++s) {
    a.Step(&push);
    b.Step(&push);
  }
  EXPECT_EQ(a.Positions(), b.Positions());
}

TEST(FemBodyTest, BadInputIsRefusedWithTheValue) {
  TetMesh mesh = Cube(0.02, 1);
  const std::vector<double> mass = LumpedNodeMasses(mesh, 1000.0);
  const FemBodyOptions options;
  ExpectInputError([&] { MakeFemBodyModel(mesh, mass, {}, FemMaterial{-1.0, 0.3, 0.0}, options); },
                   "Young's modulus must be positive and finite (got -1 Pa)");
  ExpectInputError([&] { MakeFemBodyModel(mesh, mass, {}, FemMaterial{1e5, 0.5, 0.0}, options); },
                   "Poisson ratio must be in (-1, 0.5) (got 0.5)");
  ExpectInputError([&] { MakeFemBodyModel(mesh, mass, {}, FemMaterial{1e5, 0.3, -0.1}, options); },
                   "damping time must be zero or positive (got -0.1 s)");
  FemBodyOptions no_step;
  no_step.dt_s = 0.0;
  ExpectInputError([&] { MakeFemBodyModel(mesh, mass, {}, FemMaterial{}, no_step); },
                   "the step must be positive (got 0 s)");
  TetMesh inverted = mesh;
  std::swap(inverted.T(2, 0), inverted.T(2, 1));
  ExpectInputError([&] { MakeFemBodyModel(inverted, mass, {}, FemMaterial{}, options); }, "tetrahedron 2 is inverted");
  TetMesh flat = mesh;
  flat.V.col(2).setZero();
  ExpectInputError([&] { MakeFemBodyModel(flat, mass, {}, FemMaterial{}, options); }, "tetrahedron 0 is flat");
}

}  // namespace
}  // namespace softlab
