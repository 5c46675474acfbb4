// The size field (size_field.h) against its definition, its parser's
// errors, and CGAL's meshes made with it: finer where it says, the count
// near its estimate, and refused before meshing above the limit.

#include "softlab/meshing/size_field.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "common/input_error.h"
#include "meshing/procedural.h"
#include "softlab/meshing/quality.h"
#include "softlab/meshing/tet_mesher.h"

namespace softlab {
namespace {

using testing::InputErrorOf;

TEST(SizeFieldTest, TheSizeGrowsLinearlyFromEachRegionUpToTheBase) {
  const std::vector<SizeRegion> regions = {ParseSizeRegion("plane:z=0:1mm:0.5", 1e-3, "--refine"),
                                           ParseSizeRegion("box:10,0,0,12,2,2:0.5mm:1", 1e-3, "--refine")};
  EXPECT_DOUBLE_EQ(SizeAt(0.008, regions, Eigen::Vector3d(0.0, 0.0, 0.0)), 0.001);
  EXPECT_DOUBLE_EQ(SizeAt(0.008, regions, Eigen::Vector3d(0.0, 0.0, 0.004)), 0.003);   // 1 + 0.5 x 4 mm
  EXPECT_DOUBLE_EQ(SizeAt(0.008, regions, Eigen::Vector3d(0.0, 0.0, -0.030)), 0.008);  // capped by the base
  EXPECT_DOUBLE_EQ(SizeAt(0.008, regions, Eigen::Vector3d(0.011, 0.001, 0.001)), 0.0005);  // inside the box
  // 3 mm right of and 4 mm above the box's corner edge: 5 mm away, 0.5 + 5 mm;
  // the plane gives 1 + 0.5 x 6 = 4 mm there.
  EXPECT_NEAR(SizeAt(0.008, regions, Eigen::Vector3d(0.015, 0.001, 0.006)), 0.004, 1e-15);
  EXPECT_NEAR(regions[1].Distance(Eigen::Vector3d(0.015, 0.001, 0.006)), 0.005, 1e-15);
  EXPECT_EQ(regions[1].Describe(), "box [10, 0, 0] to [12, 2, 2] mm, 0.5 mm, grading 1");
  EXPECT_EQ(regions[0].Describe(), "plane z = 0 mm, 1 mm, grading 0.5");
}

TEST(SizeFieldTest, BadSpecsAreNamed) {
  const auto error = [](const std::string& spec) {
    return InputErrorOf([&] { ParseSizeRegion(spec, 1e-3, "--refine"); });
  };
  EXPECT_EQ(error("sphere:0,0,0:1mm"), "--refine: 'sphere:0,0,0:1mm': unknown region 'sphere' (expected box or plane)");
  EXPECT_EQ(error("box:0,0,0,1,1:1mm"), "--refine: 'box:0,0,0,1,1:1mm': a box needs six coordinates, X0,Y0,Z0,X1,Y1,Z1");
  EXPECT_EQ(error("box:0,0,0,1,a,1:1mm"), "--refine: 'box:0,0,0,1,a,1:1mm': 'a' is not a number");
  EXPECT_EQ(error("box:2,0,0,1,1,1:1mm"),
            "--refine: 'box:2,0,0,1,1,1:1mm': the box's first corner must not exceed its second on any axis");
  EXPECT_EQ(error("plane:w=0:1mm"), "--refine: 'plane:w=0:1mm': a plane is AXIS=VALUE, AXIS one of x, y, z (got 'w=0')");
  EXPECT_EQ(error("plane:z=0:1mm:-1"), "--refine: 'plane:z=0:1mm:-1': the grading must be zero or positive (got -1)");
  EXPECT_EQ(error("plane:z=0"),
            "--refine: 'plane:z=0': expected box:X0,Y0,Z0,X1,Y1,Z1:SIZE[:GRADING] or plane:AXIS=VALUE:SIZE[:GRADING]");
  EXPECT_NE(error("plane:z=0:0mm").find("the size must be positive"), std::string::npos) << error("plane:z=0:0mm");
}

// The mean edge length of the tets whose centroids have z in [z0, z1].
double MeanEdgeBetween(const TetMesh& mesh, double z0, double z1) {
  double sum = 0.0;
  int count = 0;
  for (int t = 0; t < mesh.T.rows(); ++t) {
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    for (int c = 0; c < 4; ++c) centroid += mesh.V.row(mesh.T(t, c)).transpose() / 4;
    if (centroid.z() < z0 || centroid.z() > z1) continue;
    for (int a = 0; a < 4; ++a) {
      for (int b = a + 1; b < 4; ++b) sum += (mesh.V.row(mesh.T(t, a)) - mesh.V.row(mesh.T(t, b))).norm();
    }
    count += 6;
  }
  return sum / count;
}

TEST(SizeFieldTest, CgalMeshesEachPartAsItsLocalSizeAndNearTheEstimate) {
  // A 40 x 40 x 40 mm cube, 2 mm on its bottom face, 8 mm from 12 mm above it.
  const SurfaceMesh cube = testing::Box(0.04, 0.04, 0.04);
  MeshingOptions options;
  options.size_m = 0.008;
  options.refine = {ParseSizeRegion("plane:z=0:2mm:0.5", 1e-3, "--refine")};
  MeshingSummary summary;
  const TetMesh graded = MeshSurface(cube, options, &summary);
  // Each end is meshed as a uniform mesh of its local size would be (CGAL's
  // sizes bound circumradii, so edges run longer than the size).
  options.refine.clear();
  const TetMesh coarse = MeshSurface(cube, options);
  options.size_m = 0.002;
  const TetMesh fine = MeshSurface(cube, options);
  const double bottom = MeanEdgeBetween(graded, 0.0, 0.001), top = MeanEdgeBetween(graded, 0.030, 0.04);
  EXPECT_NEAR(bottom, MeanEdgeBetween(fine, 0.0, 0.001), 0.25 * bottom);
  EXPECT_NEAR(top, MeanEdgeBetween(coarse, 0.030, 0.04), 0.25 * top);
  EXPECT_LT(graded.T.rows(), fine.T.rows() / 3);
  // The estimate is within a factor of two of the count.
  const double tets = static_cast<double>(graded.T.rows());
  EXPECT_GT(summary.estimated_tets, tets / 2);
  EXPECT_LT(summary.estimated_tets, tets * 2);
}

TEST(SizeFieldTest, AFieldAboveTheTetLimitIsRefusedBeforeMeshing) {
  const SurfaceMesh cube = testing::Box(0.04, 0.04, 0.04);
  MeshingOptions options;
  options.size_m = 0.008;
  options.refine = {ParseSizeRegion("box:0,0,0,40,40,40:0.2mm", 1e-3, "--refine")};
  const std::string message = InputErrorOf([&] { MeshSurface(cube, options); });
  // 64 cm^3 / (0.18 x (0.2 mm)^3) = 4.4e7 tets.
  EXPECT_NE(message.find("mesh: the size field needs about 4444444"), std::string::npos) << message;
  EXPECT_NE(message.find(" tets, above the limit of 4000000 (raise --max-tets, or coarsen --size or --refine)"),
            std::string::npos)
      << message;
}

// Every vertex's mirror image in the plane x[axis] = value is a vertex (to 1e-12 m).
int VerticesWithoutImage(const TetMesh& mesh, int axis, double value) {
  int missing = 0;
  for (int v = 0; v < mesh.V.rows(); ++v) {
    Eigen::RowVector3d image = mesh.V.row(v);
    image[axis] = 2 * value - image[axis];
    if ((mesh.V.rowwise() - image).rowwise().norm().minCoeff() > 1e-12) ++missing;
  }
  return missing;
}

TEST(MirrorTest, AMirroredMeshIsSymmetricConformingAndHasTheSurfacesVolume) {
  // A 40 x 20 x 10 mm box, symmetric about x = 20 mm and y = 10 mm, graded
  // towards one end so that only the mirror can make it symmetric.
  const SurfaceMesh box = testing::Box(0.04, 0.02, 0.01);
  MeshingOptions options;
  options.size_m = 0.005;
  options.refine = {ParseSizeRegion("plane:x=0:1.5mm:0.5", 1e-3, "--refine")};
  options.mirror = {ParseAxisPlane("x=20", 1e-3, "--mirror"), ParseAxisPlane("y=10", 1e-3, "--mirror")};
  const TetMesh mesh = MeshSurface(box, options);
  EXPECT_EQ(VerticesWithoutImage(mesh, 0, 0.02), 0);
  EXPECT_EQ(VerticesWithoutImage(mesh, 1, 0.01), 0);
  const TetQuality quality = MeasureQuality(mesh, 0.04 * 0.02 * 0.01);
  EXPECT_EQ(quality.inverted_tets, 0);
  EXPECT_NEAR(quality.mesh_volume_m3, 0.04 * 0.02 * 0.01, 1e-12 * 0.04 * 0.02 * 0.01);
  // Conforming: the boundary is the box's six faces, closed (every boundary
  // edge used twice), with no faces left on the mirror planes.
  const Eigen::MatrixX3i faces = BoundaryFaces(mesh.T);
  double area = 0.0;
  for (int f = 0; f < faces.rows(); ++f) {
    const Eigen::Vector3d a = mesh.V.row(faces(f, 0)), b = mesh.V.row(faces(f, 1)), c = mesh.V.row(faces(f, 2));
    area += 0.5 * (b - a).cross(c - a).norm();
  }
  EXPECT_NEAR(area, 2 * (0.04 * 0.02 + 0.04 * 0.01 + 0.02 * 0.01), 1e-12);
}

TEST(MirrorTest, ASurfaceThatIsNotSymmetricIsRefused) {
  const SurfaceMesh box = testing::Box(0.04, 0.02, 0.01);
  MeshingOptions options;
  options.size_m = 0.005;
  options.mirror = {ParseAxisPlane("x=15", 1e-3, "--mirror")};
  EXPECT_NE(InputErrorOf([&] { MeshSurface(box, options); })
                .find("mesh: the surface is not symmetric about the mirror planes: the mirrored mesh's volume is 6 "
                      "cm^3 against the surface's 8 cm^3"),
            std::string::npos);
  options.mirror = {ParseAxisPlane("x=50", 1e-3, "--mirror")};
  EXPECT_EQ(InputErrorOf([&] { MeshSurface(box, options); }),
            "mesh: the plane x = 50 mm does not cut the surface (it spans 0 to 40 mm)");
}

TEST(MirrorTest, MirrorTetMeshSharesThePlanesVerticesAndReorients) {
  const TetMesh half = MakeBoxTetMesh(0.02, 0.01, 0.01, BoxCells{2, 1, 1});  // x in [-10, 10] mm
  TetMesh shifted = half;
  shifted.V.col(0).array() -= 0.01;  // x in [-20, 0] mm
  const TetMesh whole = MirrorTetMesh(shifted, 0, 0.0, 1e-12);
  // The half's 3 x 2 x 2 nodes, and the mirror's 2 x 2 x 2 off the plane.
  EXPECT_EQ(whole.V.rows(), 12 + 8);
  EXPECT_EQ(whole.T.rows(), 2 * half.T.rows());
  for (int t = 0; t < whole.T.rows(); ++t) EXPECT_GT(TetVolume(whole, t), 0) << t;
  EXPECT_EQ(VerticesWithoutImage(whole, 0, 0.0), 0);
  EXPECT_NE(InputErrorOf([&] { MirrorTetMesh(half, 0, 0.0, 1e-12); }).find("mm beyond the mirror plane"),
            std::string::npos);
}

}  // namespace
}  // namespace softlab
