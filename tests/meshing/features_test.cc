// The sharp feature curves softlab mesh protects: a box's twelve edges as
// twelve polylines between its eight corners and six patches, a crease
// shorter than the minimum length left out, the same curves every time, and
// the distance of the features from a mesh's boundary edges.

#include <gtest/gtest.h>

#include <cmath>

#include "meshing/procedural.h"
#include "softlab/meshing/features.h"

namespace softlab {
namespace {

using testing::Box;

constexpr double kFeatureAngleDeg = 60.0;

TEST(FeaturesTest, ABoxHasTwelveCurvesBetweenEightCornersAndSixPatches) {
  const SurfaceMesh box = Box(0.05, 0.02, 0.01);
  const FeatureCurves curves = SharpFeatureCurves(box, kFeatureAngleDeg, 0.0);
  // The 12 box edges are sharp (90 degrees); the 6 face diagonals are flat.
  EXPECT_EQ(curves.sharp_edges, 12);
  EXPECT_EQ(curves.creases, 1);
  EXPECT_EQ(curves.dropped_creases, 0);
  ASSERT_EQ(curves.polylines.size(), 12u);
  double length = 0.0;
  for (const std::vector<Eigen::Vector3d>& line : curves.polylines) {
    ASSERT_EQ(line.size(), 2u);  // corner to corner
    length += (line[1] - line[0]).norm();
  }
  EXPECT_NEAR(length, 4 * (0.05 + 0.02 + 0.01), 1e-15);
  int patches = 0;
  for (int p : curves.face_patch) patches = std::max(patches, p);
  EXPECT_EQ(patches, 6);
  for (int f = 0; f < box.F.rows(); f += 2) EXPECT_EQ(curves.face_patch[f], curves.face_patch[f + 1]);
  for (const std::vector<int>& incident : curves.incident_patches) EXPECT_EQ(incident.size(), 2u);
}

TEST(FeaturesTest, CreasesShorterThanTheMinimumAreLeftOut) {
  const SurfaceMesh box = Box(0.05, 0.02, 0.01);
  const double total = 4 * (0.05 + 0.02 + 0.01);
  const FeatureCurves kept = SharpFeatureCurves(box, kFeatureAngleDeg, total * 0.999);
  EXPECT_EQ(kept.polylines.size(), 12u);
  const FeatureCurves dropped = SharpFeatureCurves(box, kFeatureAngleDeg, total * 1.001);
  EXPECT_TRUE(dropped.polylines.empty());
  EXPECT_EQ(dropped.dropped_creases, 1);
  EXPECT_EQ(dropped.dropped_edges, 12);
  for (int p : dropped.face_patch) EXPECT_EQ(p, 1);  // one patch: nothing separates the faces
  // A feature angle above 90 degrees finds none of a box's edges.
  EXPECT_EQ(SharpFeatureCurves(box, 91.0, 0.0).sharp_edges, 0);
}

TEST(FeaturesTest, SmoothSurfacesHaveNoneAndTheCurvesAreTheSameEveryTime) {
  EXPECT_EQ(SharpFeatureCurves(testing::Torus(0.03, 0.01, 48, 24), kFeatureAngleDeg, 0.0).sharp_edges, 0);
  // A 48-sided cylinder: its two rims, closed curves (no corners: the sides turn by 7.5 degrees).
  const SurfaceMesh cylinder = testing::Cylinder(0.01, 0.04, 48);
  const FeatureCurves a = SharpFeatureCurves(cylinder, kFeatureAngleDeg, 0.0);
  ASSERT_EQ(a.polylines.size(), 2u);
  for (const std::vector<Eigen::Vector3d>& rim : a.polylines) {
    ASSERT_EQ(rim.size(), 49u);
    EXPECT_EQ(rim.front(), rim.back());
  }
  const FeatureCurves b = SharpFeatureCurves(cylinder, kFeatureAngleDeg, 0.0);
  EXPECT_EQ(a.polylines, b.polylines);
  EXPECT_EQ(a.face_patch, b.face_patch);
}

TEST(FeaturesTest, DistanceFromTheBoundaryEdges) {
  // x in [-0.02, 0.02], y in [-0.01, 0.01], z in [-0.06, 0].
  const TetMesh mesh = MakeBoxTetMesh(0.04, 0.02, 0.06, {2, 1, 3});
  // The tet mesh's box edge along z at x = -0.02, y = -0.01, and the same line 1 mm off it.
  const std::vector<std::vector<Eigen::Vector3d>> on = {
      {Eigen::Vector3d(-0.02, -0.01, 0), Eigen::Vector3d(-0.02, -0.01, -0.06)}};
  EXPECT_NEAR(FeatureDistance(on, mesh), 0.0, 1e-15);
  const std::vector<std::vector<Eigen::Vector3d>> off = {
      {Eigen::Vector3d(-0.021, -0.01, 0), Eigen::Vector3d(-0.021, -0.01, -0.06)}};
  EXPECT_NEAR(FeatureDistance(off, mesh), 0.001, 1e-12);
  EXPECT_EQ(FeatureDistance({}, mesh), 0.0);
}

}  // namespace
}  // namespace softlab
