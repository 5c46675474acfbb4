// The reduced-order body against what it must reproduce exactly (rigid
// motion, free fall, the span of its snapshots, its own cubature) and against
// the full softlab-fem body it was trained on (a soft cube settling on the
// ground).

#include "softlab/sim/reduced_body.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <unistd.h>

#include <cmath>
#include <cstdio>

#include "common/sanitized.h"
#include "softlab/meshing/tet_mesh.h"
#include "common/temp_folder.h"
#include "softlab/core/error.h"
#include "softlab/sim/reduced_file.h"
#include "softlab/sim/soft_reduction.h"
#include "softlab/sim/soft_world.h"

namespace softlab {
namespace {

constexpr double kExact = 1e-10;            // relative, for what is exact in floating point
constexpr double kCubatureTolerance = 1e-3;  // ECSW's training tolerance here
constexpr double kSagTolerance = 0.03;      // reduced against full settled shape, of the sag
constexpr double kSlideTolerance = 0.05;    // the slide against v0^2 / (2 mu g), at 1 ms (backward Euler: O(h))
constexpr double kCaterpillarRms = 1e-4;    // markers, reduced (24 + 8 modes) against softlab-fem over 2 s (m)
constexpr double kRoundingEnergy = 1e-12;   // J: what the inertia's mass moments leave of an exact zero
constexpr double kEnergySlack = 1e-9;       // of the initial energy: velocities are differences of positions

// A 2 cm cube resting on z = 0, its centre at (0, 0, 1 cm).
TetMesh CubeMesh(int cells) {
  TetMesh mesh = MakeBoxTetMesh(0.02, 0.02, 0.02, BoxCells{cells, cells, cells});
  mesh.V.col(2).array() += 0.02;
  return mesh;
}

std::shared_ptr<const FemBodyModel> Cube(int cells, double youngs_pa, bool ground, double damping_s = 0.0,
                                         double friction = 0.8) {
  const TetMesh mesh = CubeMesh(cells);
  FemBodyOptions options;
  options.dt_s = 0.005;
  options.ground = ground;
  options.friction = friction;
  return MakeFemBodyModel(mesh, LumpedNodeMasses(mesh, 1070.0), {}, FemMaterial{youngs_pa, 0.45, damping_s}, options);
}

// Smooth displacement fields of the cube: a stretch along x, a bend and a twist.
std::vector<Eigen::VectorXd> Fields(const FemBodyModel& model) {
  std::vector<Eigen::VectorXd> fields(3, Eigen::VectorXd(3 * model.num_nodes));
  for (int i = 0; i < model.num_nodes; ++i) {
    const Eigen::Vector3d p = model.rest.row(i).transpose() - Eigen::Vector3d(0, 0, 0.01);
    fields[0].segment<3>(3 * i) = Eigen::Vector3d(0.05 * p.x(), 0, 0);
    fields[1].segment<3>(3 * i) = Eigen::Vector3d(0, 0, 20 * p.x() * p.x());
    fields[2].segment<3>(3 * i) = Eigen::Vector3d(-p.y() * p.z() * 10, p.x() * p.z() * 10, 0);
  }
  return fields;
}

// The whole mesh, every weight 1: the reduced body's forces exact in its modes.
Cubature EveryElement(const FemBodyModel& model) {
  Cubature all;
  for (int e = 0; e < model.T.rows(); ++e) {
    all.elements.push_back(e);
    all.weights.push_back(1.0);
  }
  return all;
}

TEST(ReducedBodyTest, BodyFrameRecoversARigidMotion) {
  const auto model = Cube(2, 1e5, false);
  const Eigen::Matrix3d rotation = Eigen::AngleAxisd(1.1, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const Eigen::Vector3d shift(0.3, -0.2, 0.05);
  Eigen::MatrixX3d moved = model->rest;
  for (int i = 0; i < model->num_nodes; ++i) moved.row(i) = (rotation * model->rest.row(i).transpose() + shift).transpose();
  Eigen::Matrix3d r;
  Eigen::Vector3d c;
  BodyFrame(*model, moved, &r, &c);
  EXPECT_LT((r - rotation).norm(), kExact);
  EXPECT_LT((c - (rotation * Eigen::Vector3d(0, 0, 0.01) + shift)).norm(), kExact);
  EXPECT_LT(LocalDisplacement(*model, moved).norm(), kExact);
}

// The underside's response modes are mass-orthonormal, orthogonal to the
// rigid motions and to the modes they add to, and as many as asked.
TEST(ReducedBodyTest, GroundResponseModesAddWhatTheModesLack) {
  const auto model = Cube(3, 1e5, false);
  const PodModes pod = ComputePodModes(*model, Fields(*model), 3);
  std::vector<int> bottom;
  for (int i = 0; i < model->num_nodes; ++i) {
    if (model->rest(i, 2) < model->rest.col(2).minCoeff() + 1e-9) bottom.push_back(i);
  }
  const Eigen::MatrixXd extra = GroundResponseModes(*model, pod.modes, bottom, 4);
  ASSERT_EQ(extra.cols(), 4);
  Eigen::VectorXd m(3 * model->num_nodes);
  for (int i = 0; i < model->num_nodes; ++i) m.segment<3>(3 * i).setConstant(model->mass_kg[i]);
  EXPECT_LT((extra.transpose() * m.asDiagonal() * extra - Eigen::MatrixXd::Identity(4, 4)).norm(), 1e-9);
  EXPECT_LT((extra.transpose() * m.asDiagonal() * pod.modes).norm(), 1e-9);
  Eigen::MatrixXd both(extra.rows(), 7);
  both << pod.modes, extra;
  // The combined basis is one the reduced body takes (mass-orthonormal, the centre of mass unmoved).
  EXPECT_NO_THROW(MakeReducedBodyModel(model, both, EveryElement(*model), ReducedBodyOptions()));
}

// Snapshots that mix three fields (and the rigid motions, which are projected
// out) give back three mass-orthonormal modes spanning them, with all the energy.
TEST(ReducedBodyTest, PodModesSpanTheSnapshots) {
  const auto model = Cube(3, 1e5, false);
  const std::vector<Eigen::VectorXd> fields = Fields(*model);
  std::vector<Eigen::VectorXd> snapshots;
  for (int s = 0; s < 12; ++s) {
    Eigen::VectorXd v = std::sin(s + 1.0) * fields[0] + std::cos(2.0 * s) * fields[1] + 0.1 * s * fields[2];
    for (int i = 0; i < model->num_nodes; ++i) v(3 * i + 1) += 0.001 * s;  // a translation, projected out
    snapshots.push_back(v);
  }
  const PodModes pod = ComputePodModes(*model, snapshots, 5);
  ASSERT_EQ(pod.modes.cols(), 3);
  EXPECT_NEAR(pod.energy_captured, 1.0, kExact);
  Eigen::VectorXd m(3 * model->num_nodes);
  for (int i = 0; i < model->num_nodes; ++i) m.segment<3>(3 * i).setConstant(model->mass_kg[i]);
  const Eigen::MatrixXd gram = pod.modes.transpose() * m.asDiagonal() * pod.modes;
  EXPECT_LT((gram - Eigen::MatrixXd::Identity(3, 3)).norm(), 1e-9);
  for (int a = 0; a < 3; ++a) {  // mass-orthogonal to each translation
    Eigen::VectorXd t = Eigen::VectorXd::Zero(3 * model->num_nodes);
    for (int i = 0; i < model->num_nodes; ++i) t(3 * i + a) = 1;
    EXPECT_LT((pod.modes.transpose() * m.asDiagonal() * t).norm(), 1e-9);
  }
  // The bend lies in the span of the modes and the rigid motions.
  Eigen::MatrixXd span(3 * model->num_nodes, 9);
  span.leftCols(3) = pod.modes;
  for (int i = 0; i < model->num_nodes; ++i) {
    const Eigen::Vector3d p = model->rest.row(i).transpose();
    for (int a = 0; a < 3; ++a) {
      span.block<3, 1>(3 * i, 3 + a) = Eigen::Vector3d::Unit(a);
      span.block<3, 1>(3 * i, 6 + a) = Eigen::Vector3d::Unit(a).cross(p);
    }
  }
  const Eigen::VectorXd rest = fields[1] - span * span.colPivHouseholderQr().solve(fields[1]);
  EXPECT_LT(rest.norm(), 1e-6 * fields[1].norm());
}

// The cubature reproduces the whole mesh's reduced forces on its training
// shapes, with fewer elements and positive weights.
TEST(ReducedBodyTest, EcswCubatureMatchesTheMeshOnItsTrainingShapes) {
  const auto model = Cube(3, 1e5, false);
  const PodModes pod = ComputePodModes(*model, Fields(*model), 3);
  std::vector<Eigen::VectorXd> shapes;
  for (int s = 0; s < 8; ++s) shapes.push_back(Eigen::Vector3d(std::sin(s), std::cos(3.0 * s), 0.5 * s - 2) * 1e-4);
  const Cubature cubature = EcswCubature(*model, pod.modes, shapes, kCubatureTolerance, 1000);
  EXPECT_LE(cubature.training_error, kCubatureTolerance);
  EXPECT_LT(cubature.elements.size(), static_cast<size_t>(model->T.rows()));
  for (double w : cubature.weights) EXPECT_GT(w, 0);
}

// Exact for rigid motion: a body placed turned and shifted holds its shape,
// and it falls as backward Euler says, x_N = x_0 + h^2 g N (N + 1) / 2.
TEST(ReducedBodyTest, RigidMotionAndFreeFallAreExact) {
  const auto full = Cube(2, 1e5, false);
  const PodModes pod = ComputePodModes(*full, Fields(*full), 3);
  const Cubature all = EveryElement(*full);
  ReducedBody body(MakeReducedBodyModel(full, pod.modes, all, ReducedBodyOptions()));
  const Eigen::Matrix3d turned = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  body.SetState(turned, Eigen::Vector3d(1, 2, 3), Eigen::VectorXd::Zero(3));
  // Modes the step's inertia cannot take are refused.
  EXPECT_THROW(MakeReducedBodyModel(full, 2 * pod.modes, all, ReducedBodyOptions()), InputError);
  const int steps = 40;
  for (int n = 0; n < steps; ++n) body.Step();
  const double h = full->options.dt_s, g = full->options.gravity_m_s2.z();
  EXPECT_NEAR(body.centre().z(), 3 + h * h * g * steps * (steps + 1) / 2, kExact);
  EXPECT_NEAR(body.centre().x(), 1, kExact);
  EXPECT_LT((body.rotation() - turned).norm(), 1e-9);
  EXPECT_LT(body.shape().norm(), 1e-9);
  EXPECT_LT(body.ElasticEnergy(), kRoundingEnergy);
}

// Without gravity, ground or damping, a body let go from a deformed shape
// oscillates; backward Euler may only lose energy.
TEST(ReducedBodyTest, AFreeVibrationNeverGainsEnergy) {
  auto options = Cube(2, 1e5, false)->options;
  const TetMesh mesh = CubeMesh(2);
  options.gravity_m_s2.setZero();
  const auto full = MakeFemBodyModel(mesh, LumpedNodeMasses(mesh, 1070.0), {}, FemMaterial{1e5, 0.45, 0.0}, options);
  const PodModes pod = ComputePodModes(*full, Fields(*full), 3);
  const Cubature all = EveryElement(*full);
  ReducedBody body(MakeReducedBodyModel(full, pod.modes, all, ReducedBodyOptions()));
  body.SetState(Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero(), Eigen::Vector3d(2e-4, -1e-4, 1e-4));
  const double start = body.ElasticEnergy();
  ASSERT_GT(start, 0);
  double energy = start;
  for (int n = 0; n < 200; ++n) {
    body.Step();
    const double now = body.ElasticEnergy() + body.KineticEnergy();
    EXPECT_LE(now, energy + kEnergySlack * start) << "step " << n;
    energy = now;
  }
  EXPECT_LT(energy, 1e-3 * start);  // backward Euler damps the cube's 250 Hz modes at 5 ms
}

// A soft cube settling on a frictionless ground (whose rest shape does not
// depend on the way there): the reduced body, trained on the full body's
// settling, comes to rest in the full body's shape.
TEST(ReducedBodyTest, ASoftCubeSettlesInTheFullBodysShape) {
  const auto full_model = Cube(3, 5e3, true, 0.01, 0.0);
  FemBody full(full_model);
  std::vector<Eigen::VectorXd> snapshots;
  for (int n = 0; n < 200; ++n) {
    full.Step();
    if (n % 5 == 4) snapshots.push_back(LocalDisplacement(*full_model, full.Positions()));
  }
  const PodModes pod = ComputePodModes(*full_model, snapshots, 6);
  std::vector<Eigen::VectorXd> shapes;
  for (const Eigen::VectorXd& s : snapshots) shapes.push_back(ModalCoordinates(*full_model, pod.modes, s));
  const Cubature cubature = EcswCubature(*full_model, pod.modes, shapes, kCubatureTolerance, 1000);
  ReducedBody body(MakeReducedBodyModel(full_model, pod.modes, cubature, ReducedBodyOptions()));
  for (int n = 0; n < 200; ++n) body.Step();
  const Eigen::MatrixX3d a = full.Positions(), b = body.Positions();
  double sag = 0, error = 0;
  for (int i = 0; i < full_model->num_nodes; ++i) {
    sag = std::max(sag, (a.row(i) - full_model->rest.row(i)).norm());
    error = std::max(error, (a.row(i) - b.row(i)).norm());
  }
  ASSERT_GT(sag, 1e-5);
  EXPECT_LT(error, kSagTolerance * sag) << "sag " << sag << " m, error " << error << " m";
}

// Coulomb friction: a stiff cube sliding at v0 on the ground decelerates at
// mu g and stops after v0^2 / (2 mu g), as the full body does.
TEST(ReducedBodyTest, ASlidingCubeStopsWhereCoulombSays) {
  const double mu = 0.5, v0 = 0.2;
  const TetMesh mesh = CubeMesh(2);
  FemBodyOptions options;
  options.dt_s = 0.001;
  options.ground = true;
  options.friction = mu;
  const auto full = MakeFemBodyModel(mesh, LumpedNodeMasses(mesh, 1070.0), {}, FemMaterial{1e6, 0.45, 0.01}, options);
  const PodModes pod = ComputePodModes(*full, Fields(*full), 3);
  const Cubature all = EveryElement(*full);
  ReducedBody body(MakeReducedBodyModel(full, pod.modes, all, ReducedBodyOptions()));
  // Resting on the ground first, then pushed.
  for (int n = 0; n < 20; ++n) body.Step();
  Eigen::MatrixX3d v = Eigen::MatrixX3d::Zero(full->num_nodes, 3);
  v.col(0).setConstant(v0);
  body.SetVelocities(v);
  const double start = body.centre().x();
  for (int n = 0; n < 100; ++n) body.Step();
  const double theory = v0 * v0 / (2 * mu * 9.80665);
  EXPECT_NEAR((body.centre().x() - start) / theory, 1.0, kSlideTolerance);
  EXPECT_LT(body.KineticEnergy(), 1e-9);
}

// Training is deterministic in its seed: the same activity at the same time
// whatever was asked before.
TEST(ReducedBodyTest, TrainingActivityIsAFunctionOfRunTimeAndSeed) {
  const SoftRobotModel model = ReadSoftRobotFile(SOFTLAB_SOURCE_DIR "/data/robots/caterpillar.json");
  const std::vector<bool> later = TrainingActivity(model, 4, 1.3, 7);
  TrainingActivity(model, 4, 0.1, 7);
  EXPECT_EQ(TrainingActivity(model, 4, 1.3, 7), later);
  EXPECT_NE(TrainingActivity(model, 4, 1.3, 8), later);
  // The wave heats one group at a time, tail first; run 1 the head first.
  const std::vector<bool> first = TrainingActivity(model, 0, 0.1, 1), last = TrainingActivity(model, 1, 0.1, 1);
  for (int m : model.groups.front()) EXPECT_TRUE(first[m]);
  for (int m : model.groups.back()) EXPECT_TRUE(last[m]);
}

// The caterpillar: a reduced body trained on the full body's waves, single
// wires and random switching follows the full body through a wave it was
// not trained on (other phases) without blowing up.
TEST(ReducedBodyTest, TheReducedCaterpillarFollowsTheFullOneThroughAnUnseenWave) {
  SOFTLAB_SKIP_WHEN_SANITIZED();
  const SoftRobotModel model = ReadSoftRobotFile(SOFTLAB_SOURCE_DIR "/data/robots/caterpillar.json");
  ReductionOptions options;
  options.seconds = 2.0;
  ReductionReport report;
  const auto reduced = ReduceSoftRobot(model, options, 5, &report);
  EXPECT_EQ(report.modes, options.modes + options.ground_modes);
  EXPECT_EQ(report.ground_modes, options.ground_modes);
  EXPECT_GT(report.energy_captured, 0.999);
  EXPECT_LE(report.cubature_error, options.cubature_tolerance);
  EXPECT_TRUE(report.failures.empty());
  const ReducedComparison c =
      CompareWithFull(model, reduced, [&](double t) { return HeldOutActivity(model, 0, t); }, 2.0);
  ASSERT_EQ(c.failure, "");
  EXPECT_LT(c.marker_rms_m, kCaterpillarRms);
}

// Training is the same on any thread count: each run is one world, joined in order.
TEST(ReducedBodyTest, TrainingIsTheSameOnOneAndTwoThreads) {
  SOFTLAB_SKIP_WHEN_SANITIZED();
  const SoftRobotModel model = ReadSoftRobotFile(SOFTLAB_SOURCE_DIR "/data/robots/caterpillar.json");
  ReductionOptions options;
  options.modes = 6;
  options.seconds = 0.3;
  options.threads = 1;
  const auto one = ReduceSoftRobot(model, options, 3, nullptr);
  options.threads = 2;
  const auto two = ReduceSoftRobot(model, options, 3, nullptr);
  EXPECT_EQ(one->modes, two->modes);
  EXPECT_EQ(one->cubature.elements, two->cubature.elements);
  EXPECT_EQ(one->cubature.weights, two->cubature.weights);
}

// The reduced file reads back to the same body (the same positions after a
// second of a wave, bit for bit), and is refused for another mesh or
// material; with another step or friction the world remakes the rest.
TEST(ReducedBodyTest, TheReducedFileReadsBackAndIsRefusedForAnotherMeshOrMaterial) {
  SOFTLAB_SKIP_WHEN_SANITIZED();
  const SoftRobotModel model = ReadSoftRobotFile(SOFTLAB_SOURCE_DIR "/data/robots/caterpillar.json");
  ReductionOptions options;
  options.modes = 8;
  options.seconds = 0.3;
  ReducedFile file;
  file.body = ReduceSoftRobot(model, options, 2, &file.report);
  file.robot = model.name;
  file.mesh_sha256 = model.mesh_sha256;
  file.material_sha256 = SoftMaterialSha256(model);
  file.training = options;
  file.runs = 2;
  const std::string folder = testing::MakeTempFolder("reduced_file");
  const std::string path = folder + "/cat.reduced";
  WriteReducedFile(path, file);
  const ReducedFile back = ReadReducedFile(path, model);
  EXPECT_EQ(back.body->modes, file.body->modes);
  EXPECT_EQ(back.body->cubature.elements, file.body->cubature.elements);
  EXPECT_EQ(back.body->cubature.weights, file.body->cubature.weights);
  EXPECT_EQ(back.report.snapshots, file.report.snapshots);
  auto run = [&](std::shared_ptr<const ReducedBodyModel> body, double friction_scale) {
    SoftSimOptions sim;
    sim.body = SoftBodyKind::kReduced;
    sim.reduced = std::move(body);
    SoftRobotModel robot = model;
    robot.friction *= friction_scale;
    SoftRobotWorld world(robot, sim);
    for (int s = 0; s < 100; ++s) {
      const std::vector<bool> on = HeldOutActivity(model, 0, s * 0.01);
      for (size_t m = 0; m < on.size(); ++m) world.SetMuscle(static_cast<int>(m), on[m]);
      world.Step();
    }
    return world.NodePositions();
  };
  EXPECT_EQ(run(back.body, 1.0), run(file.body, 1.0));
  EXPECT_GT((run(file.body, 0.5) - run(file.body, 1.0)).norm(), 1e-6);  // the world's friction, not training's
  SoftRobotModel softer = model;
  softer.material.bulk.youngs_modulus_pa *= 0.9;
  EXPECT_THROW(ReadReducedFile(path, softer), InputError);
  SoftRobotModel other = model;
  other.mesh_sha256 = std::string(64, '0');
  try {
    ReadReducedFile(path, other);
    ADD_FAILURE() << "another mesh was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/mesh_sha256: made from the mesh "), std::string::npos) << e.what();
  }
  std::remove(path.c_str());
  rmdir(folder.c_str());
}

}  // namespace
}  // namespace softlab
