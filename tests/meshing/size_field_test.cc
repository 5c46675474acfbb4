// The size field (size_field.h) against its definition, its parser's
// errors, and CGAL's meshes made with it: finer where it says, the count
// near its estimate, and refused before meshing above the limit.

#include "softlab/meshing/size_field.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/input_error.h"
#include "meshing/procedural.h"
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

}  // namespace
}  // namespace softlab
