// Embedded points and region means (embedding.h) against their definitions:
// linear shape functions reproduce linear fields, so at rest a point
// embeds at itself and a box's mean is the exact centroid of the part of the
// body inside it, on any mesh of the same shape.

#include "softlab/meshing/embedding.h"

#include <gtest/gtest.h>

#include <numeric>

namespace softlab {
namespace {

// Rounding of a few hundred clipped pieces.
constexpr double kExact = 1e-12;

// A 30 x 10 x 20 mm box, x in [-15, 15], y in [-5, 5], z in [-20, 0] mm.
TetMesh Box(int cells_x, int cells_y, int cells_z) {
  return MakeBoxTetMesh(0.030, 0.010, 0.020, BoxCells{cells_x, cells_y, cells_z});
}

TEST(EmbeddingTest, APointEmbedsAtItselfWithBarycentricWeights) {
  const TetMesh mesh = Box(3, 2, 4);
  const Eigen::Vector3d p(0.0041, -0.0017, -0.0123);
  const Embedding e = EmbedPoint(mesh, p);
  ASSERT_FALSE(e.empty());
  EXPECT_LE(e.nodes.size(), 4u);
  EXPECT_NEAR(std::accumulate(e.weights.begin(), e.weights.end(), 0.0), 1.0, kExact);
  for (double w : e.weights) EXPECT_GE(w, 0.0);
  EXPECT_LT((e.rest_m - p).norm(), kExact);
  EXPECT_EQ(e.outside_m, 0.0);
  // It moves with the body: under an affine map, it is the mapped point.
  Eigen::Matrix3d a;
  a << 1.1, 0.2, 0.0, -0.1, 0.9, 0.05, 0.0, 0.3, 1.2;
  const Eigen::Vector3d t(0.01, -0.02, 0.005);
  const Eigen::MatrixX3d x = (mesh.V * a.transpose()).rowwise() + t.transpose();
  EXPECT_LT((e.At(x) - (a * p + t)).norm(), kExact);
}

TEST(EmbeddingTest, APointOutsideTheBodyReportsItsDistance) {
  const TetMesh mesh = Box(3, 2, 4);
  const Embedding e = EmbedPoint(mesh, Eigen::Vector3d(0.0, 0.0, 0.002));  // 2 mm above the top face
  ASSERT_FALSE(e.empty());
  EXPECT_NEAR(e.outside_m, 0.002, 1e-9);
  EXPECT_NEAR(e.rest_m.z(), 0.0, 1e-12);
}

TEST(EmbeddingTest, ABoxMeanIsTheExactCentroidOfTheBodyInsideIt) {
  // The box reaches past the body on two sides and cuts tets everywhere else.
  const Eigen::Vector3d low(-0.0131, -0.0077, -0.0071), high(0.0023, 0.0031, 0.004);
  const Eigen::Vector3d inside_low(-0.0131, -0.005, -0.0071), inside_high(0.0023, 0.0031, 0.0);
  const double volume = (inside_high - inside_low).prod();
  const Eigen::Vector3d centroid = (inside_low + inside_high) / 2;
  for (const TetMesh& mesh : {Box(1, 1, 1), Box(3, 2, 4), Box(7, 3, 9)}) {
    const Embedding e = EmbedBoxMean(mesh, low, high);
    ASSERT_FALSE(e.empty());
    EXPECT_NEAR(e.volume_m3, volume, kExact * volume);
    EXPECT_LT((e.rest_m - centroid).norm(), kExact);
    EXPECT_NEAR(std::accumulate(e.weights.begin(), e.weights.end(), 0.0), 1.0, kExact);
    for (double w : e.weights) EXPECT_GT(w, 0.0);
  }
}

TEST(EmbeddingTest, ABoxMeanOfTheWholeBodyIsItsCentroidWithVolumeWeights) {
  const TetMesh mesh = Box(3, 2, 4);
  const Embedding e = EmbedBoxMean(mesh, Eigen::Vector3d::Constant(-1), Eigen::Vector3d::Constant(1));
  ASSERT_EQ(e.nodes.size(), static_cast<size_t>(mesh.V.rows()));
  // Then w_n = int N_n / V = (a quarter of each tet's volume at n) / V: the lumped masses / total.
  const std::vector<double> mass = LumpedNodeMasses(mesh, 1.0);
  const double total = std::accumulate(mass.begin(), mass.end(), 0.0);
  for (size_t k = 0; k < e.nodes.size(); ++k) EXPECT_NEAR(e.weights[k], mass[e.nodes[k]] / total, kExact);
  EXPECT_LT((e.rest_m - Eigen::Vector3d(0, 0, -0.010)).norm(), kExact);
}

TEST(EmbeddingTest, ABoxThatMissesTheBodyIsEmpty) {
  const TetMesh mesh = Box(3, 2, 4);
  EXPECT_TRUE(EmbedBoxMean(mesh, Eigen::Vector3d(0.1, 0.1, 0.1), Eigen::Vector3d(0.2, 0.2, 0.2)).empty());
  // A box that only touches the body's face holds no volume.
  EXPECT_TRUE(EmbedBoxMean(mesh, Eigen::Vector3d(0.015, -1, -1), Eigen::Vector3d(0.02, 1, 1)).empty());
  EXPECT_EQ(DescribeExtentMm(mesh), "[-15, 15] x [-5, 5] x [-20, 0] mm");
}

}  // namespace
}  // namespace softlab
