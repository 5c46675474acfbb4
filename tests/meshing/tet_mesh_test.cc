#include "softlab/meshing/tet_mesh.h"

#include <gtest/gtest.h>

#include <algorithm>

#include "softlab/core/error.h"
#include "softlab/meshing/quality.h"

namespace softlab {
namespace {

TEST(TetMeshTest, BoxMeshFillsTheBoxWithPositiveTets) {
  const TetMesh mesh = MakeBoxTetMesh(0.05, 0.005, 0.2, {4, 1, 16});
  EXPECT_EQ(mesh.V.rows(), 5 * 2 * 17);
  EXPECT_EQ(mesh.T.rows(), 6 * 4 * 1 * 16);
  double volume = 0.0;
  for (int t = 0; t < mesh.T.rows(); ++t) {
    EXPECT_GT(TetVolume(mesh, t), 0.0) << "tet " << t;
    volume += TetVolume(mesh, t);
  }
  EXPECT_NEAR(volume, 0.05 * 0.005 * 0.2, 1e-15);
  EXPECT_DOUBLE_EQ(mesh.V.col(2).maxCoeff(), 0.0);
  EXPECT_DOUBLE_EQ(mesh.V.col(2).minCoeff(), -0.2);
}

TEST(TetMeshTest, KuhnSplitIsConforming) {
  // Euler characteristic of a solid box: V - E + F - T = 1. F follows from
  // 4 T = 2 F_interior + F_boundary, boundary faces = 2 triangles per cell face.
  const BoxCells cells{3, 2, 4};
  const TetMesh mesh = MakeBoxTetMesh(1, 1, 1, cells);
  const long edges = static_cast<long>(TetEdges(mesh.T).size());
  const long boundary = 2L * 2 * (cells.x * cells.y + cells.y * cells.z + cells.x * cells.z);
  const long faces = (4L * mesh.T.rows() - boundary) / 2 + boundary;
  EXPECT_EQ(mesh.V.rows() - edges + faces - mesh.T.rows(), 1);
}

TEST(TetMeshTest, RejectsBadSizes) {
  EXPECT_THROW(MakeBoxTetMesh(0, 1, 1, {1, 1, 1}), InputError);
  EXPECT_THROW(MakeBoxTetMesh(1, 1, 1, {0, 1, 1}), InputError);
}

}  // namespace
}  // namespace softlab

namespace softlab {
namespace {

double SmallestDihedral(const TetMesh& mesh) {
  double smallest = 180.0;
  for (int t = 0; t < mesh.T.rows(); ++t) {
    double angles[6], ratio;
    TetAngles(mesh, t, angles, &ratio);
    smallest = std::min(smallest, *std::min_element(angles, angles + 6));
  }
  return smallest;
}

double TotalVolume(const TetMesh& mesh) {
  double volume = 0.0;
  for (int t = 0; t < mesh.T.rows(); ++t) volume += TetVolume(mesh, t);
  return volume;
}

// A 2 x 2 x 2 box whose one interior vertex is pushed 90% of the way to a
// face: the tets between it and that face are slivers. Moving it back
// raises the smallest angle; the boundary and the volume stay exactly.
TEST(TetMeshTest, ImproveSliversMovesInteriorVerticesOnly) {
  TetMesh mesh = MakeBoxTetMesh(0.02, 0.02, 0.02, {2, 2, 2});
  const int centre = 1 + 3 * (1 + 3 * 1);
  mesh.V(centre, 0) += 0.009;
  ASSERT_GT(mesh.V(centre, 0), 0.0);
  const TetMesh before = mesh;
  const double worst = SmallestDihedral(before);
  ASSERT_LT(worst, 10.0);
  const int moves = ImproveSlivers(&mesh, 15.0, 5);
  EXPECT_GT(moves, 0);
  EXPECT_GT(SmallestDihedral(mesh), 15.0) << "from " << worst;
  for (int v = 0; v < mesh.V.rows(); ++v) {
    if (v != centre) {
      EXPECT_EQ(mesh.V.row(v), before.V.row(v)) << v;
    }
  }
  EXPECT_NEAR(TotalVolume(mesh), TotalVolume(before), 1e-18);
  for (int t = 0; t < mesh.T.rows(); ++t) EXPECT_GT(TetVolume(mesh, t), 0.0);
  // The same mesh gives the same result; a good mesh is left alone.
  TetMesh again = before;
  ImproveSlivers(&again, 15.0, 5);
  EXPECT_EQ(again.V, mesh.V);
  TetMesh good = MakeBoxTetMesh(0.02, 0.02, 0.02, {2, 2, 2});
  const TetMesh original = good;
  ImproveSlivers(&good, 15.0, 5);  // the Kuhn split's tets: dihedral angles of 45 to 90 degrees
  EXPECT_EQ(good.V, original.V);
}

}  // namespace
}  // namespace softlab
