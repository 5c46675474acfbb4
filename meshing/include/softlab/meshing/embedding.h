#pragma once
// Points and regions of a body embedded in its tetrahedral mesh's linear
// shape functions, so that what a user reads of the body (a marker, a wire's
// end, the leading edge) is a point of the body, not "the nearest node" or
// "the nodes inside a box". An Embedding is a fixed linear combination of
// node positions, x = sum_k w_k x_{n_k} with sum_k w_k = 1:
//   a point:  the barycentric coordinates of the point in the tet holding it;
//   a region: the body's mean over a box, w_n = (1/V) int_{box and body} N_n dV,
//             integrated exactly (each tet clipped by the box into tets).
// Linear shape functions reproduce linear fields, so at rest an embedded
// point is the point itself and a region's mean is the centroid of the part
// of the body inside the box, on any mesh of the same shape. A force f
// applied at an embedding is spread as w_k f (the same weights, so force and
// position are work-conjugate); at a region it is a uniform body force over
// the region, which converges under refinement where a point load does not.
// Used by the soft robot (soft_robot.h) for wires, markers and the fitness.

#include <Eigen/Core>
#include <string>
#include <unordered_map>
#include <vector>

#include "softlab/meshing/tet_mesh.h"

namespace softlab {

struct Embedding {
  std::vector<int> nodes;        // node indices into the mesh, each once, ascending
  std::vector<double> weights;   // #nodes, non-negative, summing to 1
  Eigen::Vector3d rest_m{Eigen::Vector3d::Zero()};  // the embedded point at rest (m)
  double volume_m3{0.0};         // a region's volume inside the body; 0 for a point
  double outside_m{0.0};         // a point: its distance outside the mesh (0 inside)

  /// sum_k w_k position(n_k): `position` maps a node index to an
  /// Eigen::Vector3d (or anything with the same arithmetic).
  template <typename Position>
  auto Evaluate(Position position) const -> decltype(position(0)) {
    decltype(position(0)) sum = weights[0] * position(nodes[0]);
    for (size_t k = 1; k < nodes.size(); ++k) sum += weights[k] * position(nodes[k]);
    return sum;
  }
  /// The embedded point at node positions x (#V by 3).
  Eigen::Vector3d At(const Eigen::MatrixX3d& x) const;
  bool empty() const { return nodes.empty(); }
};

/// The barycentric coordinates (4) of p in tet t, from its rest positions.
Eigen::Vector4d Barycentric(const TetMesh& mesh, int t, const Eigen::Vector3d& p);

/// Finds the tet that holds a point, through a grid of the tets' bounding
/// boxes (about one tet per cell): built once per mesh, asked many times.
/// Holds `mesh` by reference.
class TetLocator {
 public:
  explicit TetLocator(const TetMesh& mesh);
  /// The tet holding p (the one whose smallest barycentric coordinate is
  /// largest), or for a point outside every tet the nearby tet whose
  /// coordinates are least negative, with those coordinates (summing to 1,
  /// negative outside) in *weights; -1 for a mesh with no tets.
  int Locate(const Eigen::Vector3d& p, Eigen::Vector4d* weights) const;

 private:
  Eigen::Array3i CellOf(const Eigen::Vector3d& p) const;
  long Key(const Eigen::Array3i& cell) const;
  const TetMesh* mesh_;
  Eigen::RowVector3d low_;
  double cell_{0.0};
  Eigen::Array3i dims_;
  std::unordered_map<long, std::vector<int>> grid_;
};

/// TetLocator for each point (#P by 3, m): the tets (-1 for none) and the
/// coordinates (#P by 4).
struct TetCoordinates {
  Eigen::VectorXi tet;       // #P
  Eigen::MatrixX4d weights;  // #P by 4
};
TetCoordinates LocateInTets(const TetMesh& mesh, const Eigen::MatrixX3d& points);

/// p embedded in the tet that holds it (TetLocator, `locator` if given: a
/// point on a shared face or edge picks one deterministically). A point
/// outside the mesh is embedded at the nearest point of the body and its
/// distance is in outside_m; the caller decides how far is too far.
Embedding EmbedPoint(const TetMesh& mesh, const Eigen::Vector3d& p, const TetLocator* locator = nullptr);

/// The mean of the body over the axis-aligned box [low, high] (m). Empty
/// (no nodes, volume 0) if the box holds no part of the body.
Embedding EmbedBoxMean(const TetMesh& mesh, const Eigen::Vector3d& low, const Eigen::Vector3d& high);

/// "[x0, x1] x [y0, y1] x [z0, z1] mm": the mesh's extent, for errors.
std::string DescribeExtentMm(const TetMesh& mesh);

}  // namespace softlab
