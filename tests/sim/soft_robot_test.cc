// The soft caterpillar: its parametric surface, its robot file, and the SMA
// muscles in both Bullet bodies, against the model's own equations and the
// behaviour the issue names (one muscle bends the body its way; no
// actuation, no travel).

#include "softlab/sim/soft_robot.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <functional>
#include <fstream>
#include <map>

#include "common/input_error.h"
#include "common/sanitized.h"
#include "common/temp_folder.h"
#include "softlab/core/io.h"
#include "softlab/meshing/tet_io.h"
#include "softlab/meshing/tet_mesher.h"
#include "softlab/sim/peristaltic_wave.h"
#include "softlab/sim/soft_world.h"

namespace softlab {
namespace {

const std::string kRobot = std::string(SOFTLAB_SOURCE_DIR) + "/data/robots/caterpillar.json";

const SoftRobotModel& Caterpillar() {
  static const SoftRobotModel model = ReadSoftRobotFile(kRobot);
  return model;
}

int MuscleIndex(const SoftRobotModel& model, const std::string& name) {
  for (size_t m = 0; m < model.muscles.size(); ++m) {
    if (model.muscles[m].name == name) return static_cast<int>(m);
  }
  ADD_FAILURE() << "no muscle " << name;
  return 0;
}

TEST(CaterpillarShapeTest, SurfaceIsClosedOutwardAndHasTheBoxesVolume) {
  const CaterpillarShape s;
  const SurfaceMesh surface = MakeCaterpillarSurface(s);
  // Every directed edge appears once and its reverse once: closed, manifold, consistently oriented.
  std::map<std::pair<int, int>, int> edges;
  double volume = 0.0;
  for (int f = 0; f < surface.F.rows(); ++f) {
    for (int k = 0; k < 3; ++k) ++edges[{surface.F(f, k), surface.F(f, (k + 1) % 3)}];
    const Eigen::Vector3d a = surface.V.row(surface.F(f, 0)), b = surface.V.row(surface.F(f, 1)),
                          c = surface.V.row(surface.F(f, 2));
    volume += a.dot(b.cross(c)) / 6.0;
  }
  for (const auto& [edge, count] : edges) {
    EXPECT_EQ(count, 1);
    EXPECT_EQ(edges.count({edge.second, edge.first}), 1u);
  }
  const double expected = s.segments * s.segment_length_m * s.height_m * s.width_m +
                          (s.segments - 1) * s.gap_m * s.neck_height_m * s.neck_width_m;
  EXPECT_NEAR(volume, expected, 1e-12 * expected);  // positive: outward
}

TEST(CaterpillarShapeTest, RejectsANeckWiderThanTheBody) {
  CaterpillarShape s;
  s.neck_width_m = 0.03;
  try {
    MakeCaterpillarSurface(s);
    FAIL() << "accepted a neck wider than the body";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("neck must be positive and smaller"), std::string::npos) << e.what();
  }
}

TEST(SoftRobotFileTest, BundledCaterpillarHasSixteenMusclesInFourGroupsOfFour) {
  const SoftRobotModel& model = Caterpillar();
  ASSERT_EQ(model.muscles.size(), 16u);
  ASSERT_EQ(model.groups.size(), 4u);
  for (const std::vector<int>& group : model.groups) EXPECT_EQ(group.size(), 4u);
  EXPECT_EQ(model.markers.size(), 6u);  // one per segment and the leading edge
  EXPECT_NEAR(model.mesh.V.col(2).minCoeff(), 0.0, 1e-15);
  // Mass: density x the body's volume (the mesh fills the surface to within 1%).
  const CaterpillarShape s;
  const double volume = s.segments * s.segment_length_m * s.height_m * s.width_m +
                        (s.segments - 1) * s.gap_m * s.neck_height_m * s.neck_width_m;
  EXPECT_NEAR(model.total_mass_kg(), model.material.bulk.density_kg_m3 * volume,
              0.01 * model.material.bulk.density_kg_m3 * volume);
}

// A copy of the bundled robot file with `edit` applied, beside its mesh.
std::string EditedRobot(const std::string& tag, const std::function<void(Json*)>& edit) {
  const std::string folder = testing::MakeTempFolder(tag);
  Json json = ParseJsonText(ReadFileBytes(kRobot), kRobot);
  json["mesh"] = Caterpillar().mesh_path;
  edit(&json);
  const std::string path = folder + "/robot.json";
  WriteFileAtomic(path, json.dump(2));
  return path;
}

// `call` throws an InputError whose message contains `expected`.
void ExpectInputError(const std::function<void()>& call, const std::string& expected) {
  const std::string message = testing::InputErrorOf(call);
  EXPECT_NE(message.find(expected), std::string::npos) << message;
}

TEST(SoftRobotFileTest, AnAnchorBoxOutsideTheBodyIsAnError) {
  const std::string path = EditedRobot("anchor", [](Json* json) {
    (*json)["muscles"][3]["b"]["min_m"] = {0.5, 0.5, 0.5};
    (*json)["muscles"][3]["b"]["max_m"] = {0.6, 0.6, 0.6};
  });
  ExpectInputError([&] { ReadSoftRobotFile(path); },
                   path + ": /muscles/3/b: end b of muscle 'gap1_bottom_right': the box (500, 500, 500) mm to (600, "
                          "600, 600) mm holds no part of the body (the mesh spans [0, 140] x [-10, 10] x [0, 16] mm)");
}

TEST(SoftRobotFileTest, AWirePointOutsideTheBodyIsAnError) {
  const std::string path = EditedRobot("wire_point", [](Json* json) {
    (*json)["muscles"][0]["a"] = {{"point_m", {0.018, 0.0, 0.020}}};
  });
  ExpectInputError([&] { ReadSoftRobotFile(path); },
                   path + ": /muscles/0/a/point_m: end a of muscle 'gap1_top_left' at (18, 0, 20) mm is 4 mm "
                          "outside the body (the mesh spans [0, 140] x [-10, 10] x [0, 16] mm)");
}

TEST(SoftRobotFileTest, AMarkerOutsideTheBodyIsAnError) {
  const std::string path = EditedRobot("marker", [](Json* json) {
    (*json)["markers"][2]["point_m"] = {0.025, 0.008, 0.0085};  // in the gap, 4 mm beside the neck
  });
  ExpectInputError([&] { ReadSoftRobotFile(path); },
                   path + ": /markers/2/point_m: marker 'S3' at (25, 8, 8.5) mm is 4 mm outside the body");
}

// The caterpillar's surface meshed at `size_m`, with the bundled robot file's
// muscles, markers and leading edge.
SoftRobotModel CaterpillarMeshedAt(double size_m, bool mirrored = false) {
  MeshingOptions options;
  options.size_m = size_m;
  const CaterpillarShape s;
  if (mirrored) options.mirror = {{0, (s.segments * s.segment_length_m + (s.segments - 1) * s.gap_m) / 2}, {1, 0.0}};
  const TetMesh mesh = MeshSurface(MakeCaterpillarSurface(CaterpillarShape()), options);
  const std::string folder = testing::MakeTempFolder("caterpillar_mesh");
  WriteTetMesh(mesh, folder + "/caterpillar.vtk");
  Json json = ParseJsonText(ReadFileBytes(kRobot), kRobot);
  json["mesh"] = folder + "/caterpillar.vtk";
  return ParseSoftRobotJson(json.dump(), folder + "/robot.json");
}

TEST(SoftRobotFileTest, WiresMarkersAndTheLeadingEdgeAreTheFilesOnEveryMesh) {
  // The anchor boxes' centres are 14 mm apart along x (the 10 mm gap and
  // half of each 4 mm anchor); their means are the boxes' centroids on any
  // mesh, as are the markers' points and the leading edge's slab mean.
  const CaterpillarShape s;
  const double wire = s.gap_m + s.anchor_depth_m;
  const double length = s.segments * s.segment_length_m + (s.segments - 1) * s.gap_m;
  const std::vector<SoftRobotModel> models = {Caterpillar(), CaterpillarMeshedAt(0.004), CaterpillarMeshedAt(0.003)};
  EXPECT_NE(models[0].num_nodes(), models[1].num_nodes());
  EXPECT_NE(models[1].num_nodes(), models[2].num_nodes());
  for (const SoftRobotModel& model : models) {
    SCOPED_TRACE(std::to_string(model.num_nodes()) + " nodes");
    for (const SoftMuscle& muscle : model.muscles) {
      const Eigen::Vector3d d = muscle.b.rest_m - muscle.a.rest_m;
      EXPECT_NEAR(muscle.rest_length_m, wire, 1e-9) << muscle.name;
      EXPECT_LT(std::acos(std::min(1.0, d.x() / d.norm())), 1e-6) << muscle.name;  // along +x (rad)
      // The bottom anchors' centre is half an anchor above the ground.
      const double z = muscle.name.find("bottom") != std::string::npos ? s.anchor_size_m / 2
                                                                       : s.height_m - s.anchor_size_m / 2;
      EXPECT_NEAR(muscle.a.rest_m.z(), z, 1e-9) << muscle.name;
      EXPECT_NEAR(muscle.a.volume_m3, s.anchor_depth_m * s.anchor_size_m * s.anchor_size_m, 1e-15) << muscle.name;
    }
    for (const SoftMarker& marker : model.markers) EXPECT_EQ(marker.at.outside_m, 0.0) << marker.name;
    EXPECT_NEAR(model.markers[0].at.rest_m.x(), s.segment_length_m / 2, 1e-12);
    EXPECT_NEAR(model.markers[0].at.rest_m.z(), s.height_m, 1e-12);
    EXPECT_NEAR(model.leading_edge.rest_m.x(), length - 0.0005, 1e-9);  // the mean of the front 1 mm
  }
}

TEST(SoftRobotFileTest, AMissingMeshNamesTheFile) {
  const std::string path = EditedRobot("mesh", [](Json* json) { (*json)["mesh"] = "nowhere.vtk"; });
  try {
    ReadSoftRobotFile(path);
    FAIL() << "accepted a missing mesh";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find(path + ": /mesh: "), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("nowhere.vtk"), std::string::npos) << e.what();
  }
}

TEST(SoftWorldTest, PositionBasedBodyNeedsThePbdBlock) {
  SoftRobotModel model = Caterpillar();
  model.material.has_pbd = false;
  model.material.bulk.name = "plain";
  try {
    SoftRobotWorld world(model, SoftSimOptions());
    FAIL() << "ran pbd without a pbd block";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("material 'plain' has no pbd block"), std::string::npos) << e.what();
  }
}

TEST(SoftWorldTest, HeatFollowsTheFirstOrderLagExactly) {
  SoftRobotWorld world(Caterpillar(), SoftSimOptions());
  const SmaParameters& p = Caterpillar().sma;
  world.SetMuscle(0, true);
  for (int s = 0; s < 20; ++s) world.Step();
  EXPECT_NEAR(world.MuscleHeat(0), 1.0 - std::exp(-world.time_s() / p.heating_s), 1e-12);
  EXPECT_EQ(world.MuscleHeat(1), 0.0);
  const double hot = world.MuscleHeat(0);
  world.SetMuscle(0, false);
  for (int s = 0; s < 20; ++s) world.Step();
  EXPECT_NEAR(world.MuscleHeat(0), hot * std::exp(-20 * world.dt_s() / p.cooling_s), 1e-12);
}

struct Bend {
  double own_shortening;       // fractional shortening of the muscle heated
  double opposite_shortening;  // of the muscle on the other side of the same gap
  double head_y_m;             // head marker's sideways motion (+y is left)
};

// Settles 0.2 s, then heats one muscle for `seconds`. On frictionless
// ground, so the body is free to bend (on the bundled 0.8 the front half's
// friction, 0.16 N, outweighs what bending it takes).
Bend HeatOne(const SoftSimOptions& options, const std::string& heated, const std::string& opposite, double seconds) {
  SoftRobotModel model = Caterpillar();
  model.friction = 0.0;
  SoftRobotWorld world(model, options);
  const int m = MuscleIndex(model, heated), o = MuscleIndex(model, opposite);
  int head = 0;
  for (size_t k = 0; k < model.markers.size(); ++k) {
    if (model.markers[k].name == "HEAD") head = static_cast<int>(k);
  }
  const long settle = std::lround(0.2 / world.dt_s()), steps = std::lround(seconds / world.dt_s());
  for (long s = 0; s < settle; ++s) world.Step();
  const double own0 = world.MuscleLength(m), opposite0 = world.MuscleLength(o);
  const double head0 = world.MarkerPosition(head).y();
  world.SetMuscle(m, true);
  for (long s = 0; s < steps; ++s) world.Step();
  EXPECT_EQ(world.CheckHealth(), "");
  return {1 - world.MuscleLength(m) / own0, 1 - world.MuscleLength(o) / opposite0,
          world.MarkerPosition(head).y() - head0};
}

TEST(SoftWorldTest, OneMuscleShortensItsGapAndBendsTheBodyItsWay) {
  const double strain = Caterpillar().sma.strain;
  const Bend left = HeatOne(SoftSimOptions(), "gap2_top_left", "gap2_top_right", 1.0);
  // The position-based wire reaches its free strain (links at rest length).
  EXPECT_NEAR(left.own_shortening, strain, 0.1 * strain);
  EXPECT_GT(left.own_shortening, left.opposite_shortening + 0.5 * strain);
  EXPECT_GT(left.head_y_m, 1e-4);
  const Bend right = HeatOne(SoftSimOptions(), "gap2_top_right", "gap2_top_left", 1.0);
  EXPECT_GT(right.own_shortening, right.opposite_shortening + 0.5 * strain);
  EXPECT_LT(right.head_y_m, -1e-4);
}

TEST(SoftWorldTest, FemBodyBendsTheSameWay) {
  SoftSimOptions fem;
  fem.body = SoftBodyKind::kFem;
  // 0.2 s of heating at 0.3 N: the head turns 0.49 mm (measured; 5.8 mm after 1 s).
  const Bend left = HeatOne(fem, "gap2_top_left", "gap2_top_right", 0.2);
  EXPECT_GT(left.own_shortening, left.opposite_shortening);
  EXPECT_GT(left.head_y_m, 2e-4);
}

// Gap 1's four wires heated for 0.2 s on frictionless ground: their mean
// shortening (m) and tension (N).
struct GapPull {
  double shortening_m, tension_n, heat;
};
GapPull HeatGapOne(const SoftRobotModel& model, const SoftSimOptions& options) {
  SoftRobotWorld world(model, options);
  const long settle = std::lround(0.1 / world.dt_s()), steps = std::lround(0.2 / world.dt_s());
  for (long s = 0; s < settle; ++s) world.Step();
  const std::vector<int>& gap = model.groups[0];
  std::vector<double> rest;
  for (int m : gap) rest.push_back(world.MuscleLength(m));
  for (int m : gap) world.SetMuscle(m, true);
  for (long s = 0; s < steps; ++s) world.Step();
  EXPECT_EQ(world.CheckHealth(), "");
  GapPull r{0, 0, world.MuscleHeat(gap[0])};
  for (size_t k = 0; k < gap.size(); ++k) {
    r.shortening_m += (rest[k] - world.MuscleLength(gap[k])) / gap.size();
    r.tension_n += world.MuscleTension(gap[k]) / gap.size();
  }
  return r;
}

// Both FEM bodies solve the wires inside their implicit steps (softlab-fem
// as tendons, Bullet's as a force with its stiffness as the differential),
// so a gap's contraction is the balance of one wire law against one
// material and must agree. With the pull rising over half the contraction
// (sma.ramp 0.5) Bullet's single Newton step resolves the spring: 0.4435
// against 0.4439 mm (measured). The wire never pulls below its heated rest
// length, so neither body shortens it by more than strain x heat.
TEST(SoftWorldTest, BothFemBodiesContractAGapAlike) {
  constexpr double kWireAgreement = 0.01;  // relative
  SoftRobotModel model = Caterpillar();
  model.friction = 0.0;
  model.sma.ramp = 0.5;
  SoftSimOptions own, bullet;
  own.body = SoftBodyKind::kSoftlabFem;
  bullet.body = SoftBodyKind::kFem;
  const GapPull a = HeatGapOne(model, own), b = HeatGapOne(model, bullet);
  EXPECT_NEAR(a.shortening_m, b.shortening_m, kWireAgreement * b.shortening_m);
  EXPECT_NEAR(a.tension_n, b.tension_n, 0.05 * b.tension_n);
  double length = 0;
  for (int m : model.groups[0]) length += model.muscles[m].rest_length_m / model.groups[0].size();
  for (const GapPull& p : {a, b}) {
    EXPECT_GT(p.shortening_m, 0.5 * model.sma.strain * p.heat * length);
    EXPECT_LT(p.shortening_m, model.sma.strain * p.heat * length);
  }
}

// The hand-made wave on softlab-fem, one whole wave (five phases of 0.5 s):
// on ground with friction the direction of the wave sets the direction of
// travel (the tail-to-head wave moves the centre of mass forward, the
// reverse back), and a heated gap shortens by at most its wires' strain.
TEST(SoftWorldTest, TheWavesDirectionSetsTheTravels) {
  SOFTLAB_SKIP_WHEN_SANITIZED();  // two 2.5 s waves on softlab-fem
  const SoftRobotModel& model = Caterpillar();
  SoftSimOptions own;
  own.body = SoftBodyKind::kSoftlabFem;
  PeristalticWaveOptions wave;
  wave.seconds = 2.5;
  double length = 0;
  for (int m : model.groups[0]) length += model.muscles[m].rest_length_m / model.groups[0].size();
  for (bool tail_to_head : {true, false}) {
    wave.tail_to_head = tail_to_head;
    const PeristalticWaveResult r = RunPeristalticWave(model, own, wave);
    EXPECT_EQ(r.failure, "");
    EXPECT_EQ(r.waves, 1);
    // Measured: +0.304 and -0.267 mm; a tenth of a millimetre is far above
    // what no actuation moves (NoActuationMeansNoTravel).
    EXPECT_GT(tail_to_head ? r.com_travel_m : -r.com_travel_m, 1e-4) << "tail to head: " << tail_to_head;
    EXPECT_GT(r.contraction_m, 0.5 * model.sma.strain * length);
    EXPECT_LT(r.contraction_m, model.sma.strain * length);
  }
  wave.seconds = 0;
  EXPECT_NE(testing::InputErrorOf([&] { RunPeristalticWave(model, own, wave); }).find("duration must be positive"),
            std::string::npos);
}

TEST(SoftWorldTest, NoActuationMeansNoTravel) {
  const SoftRobotModel& model = Caterpillar();
  SoftRobotWorld world(model, SoftSimOptions());
  const double rest_z = world.CenterOfMass().z();
  for (int s = 0; s < 40; ++s) world.Step();  // settle 0.2 s
  const double edge0 = world.LeadingEdgeX();
  const Eigen::Vector3d com0 = world.CenterOfMass();
  for (int s = 0; s < 600; ++s) world.Step();
  EXPECT_EQ(world.CheckHealth(), "");
  EXPECT_LT(std::abs(world.LeadingEdgeX() - edge0), 1e-4);
  EXPECT_LT((world.CenterOfMass() - com0).head<2>().norm(), 1e-4);
  // Resting on its own weight, a 16 mm block of 169 kPa silicone sinks by
  // about rho g H^2 / (2 E) = 8 um; allow 50 um.
  EXPECT_NEAR(world.CenterOfMass().z(), rest_z, 5e-5);
}

TEST(SoftWorldTest, SameCommandsGiveBitIdenticalRuns) {
  auto run = [] {
    SoftRobotWorld world(Caterpillar(), SoftSimOptions());
    for (int s = 0; s < 200; ++s) {
      world.SetMuscle(s / 20 % 16, (s / 10) % 2 == 0);
      world.Step();
    }
    return world.NodePositions();
  };
  EXPECT_EQ(run(), run());
}

}  // namespace
}  // namespace softlab

namespace softlab {
namespace {

TEST(SoftWorldTest, OnAMirroredMeshTheWavesTravelEquallyBothWays) {
  // The body and the wave are mirror images front to back: on a mesh with
  // the same symmetry the centre of mass travels as far back as forward.
  constexpr double kSymmetry = 0.03;
  SOFTLAB_SKIP_WHEN_SANITIZED();
  const SoftRobotModel model = CaterpillarMeshedAt(0.008, /*mirrored=*/true);
  SoftSimOptions options;
  options.body = SoftBodyKind::kSoftlabFem;
  PeristalticWaveOptions wave;
  wave.seconds = 2.5;  // one wave
  const PeristalticWaveResult forward = RunPeristalticWave(model, options, wave);
  wave.tail_to_head = false;
  const PeristalticWaveResult backward = RunPeristalticWave(model, options, wave);
  ASSERT_GT(forward.com_travel_m, 1e-4);
  EXPECT_NEAR(-backward.com_travel_m, forward.com_travel_m, kSymmetry * forward.com_travel_m);
}

}  // namespace
}  // namespace softlab
