#include "softlab/meshing/tet_mesh.h"

#include <gtest/gtest.h>

#include "softlab/core/error.h"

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
