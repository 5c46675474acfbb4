// Checking, repairing and meshing surfaces with CGAL: clean procedural and real
// inputs give positive, accurate, well-shaped meshes; broken ones are named.

#include <gtest/gtest.h>

#include <array>
#include <string>

#include "common/shared_data.h"
#include "meshing/procedural.h"
#include "softlab/core/error.h"
#include "softlab/meshing/quality.h"
#include "softlab/meshing/repair.h"
#include "softlab/meshing/surface_check.h"
#include "softlab/meshing/tet_mesher.h"

namespace softlab {
namespace {

using testing::Box;
using testing::Cylinder;
using testing::Torus;

// Volume of the tet mesh against the volume the surface encloses, default settings.
constexpr double kVolumeTolerancePercent = 1.0;
// Real scans have more fine detail than the default size resolves.
constexpr double kRealVolumeTolerancePercent = 2.0;
// The goals: no dihedral angle under 10 degrees, and at most 0.1% of the
// tets under 15. CGAL's exudation, boundary peeling and ImproveSlivers (the
// vertex moves) reach 15 degrees on every clean input tried, once the
// creases shorter than a tenth of the body are left unprotected (features.h).
constexpr double kMinDihedralDeg = 10.0;
constexpr double kMaxFractionBelow15Deg = 1e-3;

TetQuality MeshAndMeasure(const SurfaceMesh& surface, MeshingOptions options = {}) {
  const SurfaceDefects defects = CheckSurface(surface);
  EXPECT_TRUE(defects.ok()) << defects.Describe();
  const TetMesh mesh = MeshSurface(surface, options);
  return MeasureQuality(mesh, EnclosedVolume(surface));
}

TEST(MesherTest, CleanProceduralInputsMeshAccuratelyWithGoodAngles) {
  struct Case {
    const char* name;
    SurfaceMesh surface;
  };
  for (const Case& c : {Case{"box", Box(0.05, 0.02, 0.01)}, Case{"cylinder", Cylinder(0.01, 0.04, 48)},
                        Case{"torus", Torus(0.03, 0.01, 48, 24)}}) {
    const TetQuality q = MeshAndMeasure(c.surface);
    EXPECT_GT(q.tets, 100) << c.name;
    EXPECT_EQ(q.inverted_tets, 0) << c.name;
    EXPECT_LT(std::abs(q.volume_error_percent), kVolumeTolerancePercent) << c.name << "\n" << q.Table();
    EXPECT_GE(q.min_dihedral_deg, kMinDihedralDeg) << c.name << "\n" << q.Table();
    EXPECT_EQ(q.slivers_below_10deg, 0) << c.name << "\n" << q.Table();
    EXPECT_LE(q.tets_below_15deg, kMaxFractionBelow15Deg * q.tets) << c.name << "\n" << q.Table();
  }
}

TEST(MesherTest, BoxWithFeaturesKeepsItsVolumeExactly) {
  const TetQuality q = MeshAndMeasure(Box(0.05, 0.02, 0.01));
  EXPECT_NEAR(q.mesh_volume_m3, 0.05 * 0.02 * 0.01, 1e-12);
}

TEST(MesherTest, SizeControlsResolution) {
  MeshingOptions coarse, fine;
  coarse.size_m = 0.01;
  fine.size_m = 0.005;
  const SurfaceMesh cylinder = Cylinder(0.01, 0.04, 48);
  EXPECT_GT(MeshSurface(cylinder, fine).T.rows(), 3 * MeshSurface(cylinder, coarse).T.rows());
}

TEST(MesherTest, RefusesOpenSurfacesItself) {
  try {
    MeshSurface(Box(1, 1, 1, 0, 2), {});
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "mesh: cannot mesh: 4 boundary edges (the surface is open)");
  }
}

TEST(SurfaceCheckTest, NamesEveryDefect) {
  const SurfaceDefects open = CheckSurface(Box(1, 1, 1, 0, 2));
  EXPECT_EQ(open.boundary_edges, 4);
  EXPECT_FALSE(open.ok());
  EXPECT_NE(open.Describe().find("4 boundary edges (the surface is open)"), std::string::npos);

  const SurfaceDefects crossing = CheckSurface(testing::IntersectingBoxes());
  EXPECT_GT(crossing.self_intersections, 0);
  EXPECT_NE(crossing.Describe().find("self-intersecting"), std::string::npos);

  const SurfaceDefects inward = CheckSurface(testing::InwardBox());
  EXPECT_NEAR(inward.volume_m3, -1.0, 1e-12);
  EXPECT_NE(inward.Describe().find("faces point inward"), std::string::npos);

  SurfaceMesh degenerate = Box(1, 1, 1);
  degenerate.F(0, 1) = degenerate.F(0, 0);
  EXPECT_EQ(CheckSurface(degenerate).degenerate_faces, 1);

  SurfaceMesh flat = Box(1, 1, 1);
  flat.V.col(2).setZero();
  EXPECT_FALSE(CheckSurface(flat).ok());

  const SurfaceDefects clean = CheckSurface(Torus(1, 0.3, 16, 8));
  EXPECT_TRUE(clean.ok()) << clean.Describe();
  EXPECT_EQ(clean.self_intersections, 0);
}

TEST(RepairTest, SoupRepairFixesOrientationAndDuplicates) {
  std::vector<std::string> changes;
  const SurfaceMesh fixed = RepairSurface(testing::InwardBox(), {RepairMode::kSoup}, &changes);
  EXPECT_TRUE(CheckSurface(fixed).ok()) << CheckSurface(fixed).Describe();
  EXPECT_NEAR(EnclosedVolume(fixed), 1.0, 1e-12);
  ASSERT_FALSE(changes.empty());

  // Every triangle with its own three corners (an STL-like soup): merged back.
  const SurfaceMesh box = Box(1, 1, 1);
  SurfaceMesh soup;
  soup.V.resize(3 * box.F.rows(), 3);
  soup.F.resize(box.F.rows(), 3);
  for (int f = 0; f < box.F.rows(); ++f) {
    for (int c = 0; c < 3; ++c) {
      soup.V.row(3 * f + c) = box.V.row(box.F(f, c));
      soup.F(f, c) = 3 * f + c;
    }
  }
  EXPECT_FALSE(CheckSurface(soup).ok());
  EXPECT_TRUE(CheckSurface(RepairSurface(soup, {RepairMode::kSoup}, &changes)).ok());
}

TEST(RepairTest, WrapClosesHolesAndRemovesIntersections) {
  // alpha must exceed the hole (1 x 1) to close it; the offset keeps the wrap near the input.
  struct Case {
    SurfaceMesh broken;
    double alpha_m;
    double volume_m3;  // of the closed shape
  };
  for (const Case& c : {Case{Box(1, 1, 1, 0, 2), 1.5, 1.0}, Case{testing::IntersectingBoxes(), 0.1, 1.5}}) {
    const SurfaceMesh wrapped = RepairSurface(c.broken, {RepairMode::kWrap, c.alpha_m, 0.01}, nullptr);
    const SurfaceDefects defects = CheckSurface(wrapped);
    EXPECT_TRUE(defects.ok()) << defects.Describe();
    // Outside the input by about the offset, rounded at corners: within 10%.
    EXPECT_NEAR(EnclosedVolume(wrapped) / c.volume_m3, 1.0, 0.1);
  }
}

// Each clean real mesh on its own, so that ctest runs them side by side.
class RealMeshTest : public ::testing::TestWithParam<const char*> {};

TEST_P(RealMeshTest, MeshesWithItsVolumeAndNoSliver) {
  const std::string folder = testing::SharedDataDir("meshes");
  if (folder.empty()) GTEST_SKIP() << "../shared/data/meshes is absent: real-mesh test skipped";
  const std::string name = GetParam();
  const bool finger = name == "finger.stl";  // in millimetres
  const SurfaceMesh surface = ReadSurface(folder + "/" + name, SurfaceFormat::kAuto, finger ? 1e-3 : 1.0);
  const TetQuality q = MeshAndMeasure(surface);
  EXPECT_EQ(q.inverted_tets, 0) << name;
  EXPECT_LT(std::abs(q.volume_error_percent), kRealVolumeTolerancePercent) << name << "\n" << q.Table();
  EXPECT_GE(q.min_dihedral_deg, kMinDihedralDeg) << name << "\n" << q.Table();
  EXPECT_LE(q.tets_below_15deg, kMaxFractionBelow15Deg * q.tets) << name << "\n" << q.Table();
}

INSTANTIATE_TEST_SUITE_P(Clean, RealMeshTest,
                         ::testing::Values("cube.off", "sphere.off", "elephant.off", "fandisk.off", "bunny.off",
                                           "finger.stl"),
                         [](const ::testing::TestParamInfo<const char*>& info) {
                           std::string name = info.param;
                           return name.substr(0, name.find('.'));
                         });

TEST(MesherTest, BrokenRealMeshesAreNamedAndTheCowMeshesOnceWrapped) {
  const std::string folder = testing::SharedDataDir("meshes");
  if (folder.empty()) GTEST_SKIP() << "../shared/data/meshes is absent: real-mesh test skipped";
  EXPECT_GT(CheckSurface(ReadSurface(folder + "/cube-ouvert.off")).boundary_edges, 0);
  EXPECT_GT(CheckSurface(ReadSurface(folder + "/hedra_open.off")).boundary_edges, 0);
  EXPECT_GT(CheckSurface(ReadSurface(folder + "/pig.off")).boundary_edges, 0);
  const SurfaceMesh cow = ReadSurface(folder + "/cow.obj");
  EXPECT_FALSE(CheckSurface(cow).ok());
  // The self-intersecting cow meshes once wrapped.
  RepairOptions wrap{RepairMode::kWrap, 0.0, 0.0};
  const SurfaceMesh wrapped = RepairSurface(cow, wrap, nullptr);
  EXPECT_TRUE(CheckSurface(wrapped).ok());
  EXPECT_EQ(MeshAndMeasure(wrapped).inverted_tets, 0);
}

}  // namespace
}  // namespace softlab
