#pragma once
// Tetrahedral meshes as plain arrays (libigl convention), the structured box
// mesher used by the stretch test, and small geometric helpers. Meshes of CAD
// models come from MeshSurface (tet_mesher.h); this header only needs Eigen.

#include <Eigen/Core>
#include <vector>

namespace softlab {

/// A tetrahedral mesh. Tets are positively oriented (det[v1-v0, v2-v0, v3-v0] > 0).
struct TetMesh {
  Eigen::MatrixX3d V;  // #V by 3 node positions (m)
  Eigen::MatrixX4i T;  // #T by 4 node indices into V
};

/// The triangles used by exactly one tet, oriented outward (counter-clockwise
/// seen from outside), sorted. #F by 3 indices into V.
Eigen::MatrixX3i BoundaryFaces(const Eigen::MatrixX4i& T);

/// Removes slivers (tets with a dihedral angle below `min_dihedral_deg`) that
/// sit on the boundary, where removing them keeps the boundary a closed
/// manifold: a sliver with two boundary faces whose opposite edge is not on
/// the boundary yet, or with three boundary faces whose apex no other tet uses.
/// Such slivers are nearly flat caps between surface vertices, so the volume
/// barely changes. Repeats until none is left; returns how many were removed.
/// Vertices left unused stay in V (CompactTetMesh removes them).
int PeelBoundarySlivers(TetMesh* mesh, double min_dihedral_deg);

/// Where ImproveSlivers may move boundary vertices: onto the triangles of
/// `surface` (the surface the mesh was made from) near each, never the
/// `pinned` ones (#V flags: vertices on protected features and corners).
struct SliverSurface {
  const Eigen::MatrixX3d* V{nullptr};  // the surface's vertices and faces
  const Eigen::MatrixX3i* F{nullptr};
  std::vector<char> pinned;
};

/// Moves vertices of the tets whose smallest dihedral angle is under
/// `target_deg` to raise the smallest dihedral angle around each (a pattern
/// search along the axes, in steps of 20% down to 2% of the shortest edge at
/// the vertex, a move kept only when that smallest angle grows and no tet
/// around it inverts), worst tets first, for up to `passes` passes. Interior
/// vertices only, so that the boundary and the volume do not change; with
/// `along`, boundary vertices too, each move projected onto the surface and
/// refused if a boundary face around the vertex turns by more than 60
/// degrees. The same mesh gives the same result. Returns the moves kept.
int ImproveSlivers(TetMesh* mesh, double target_deg, int passes, const SliverSurface* along = nullptr);

/// Flips negatively oriented tets (swapping two corners) and removes vertices
/// no tet uses, renumbering T. Returns the number of vertices removed; writes
/// the number of tets flipped to *flipped if given.
int CompactTetMesh(TetMesh* mesh, int* flipped = nullptr);

/// Cells of a box mesh along each axis.
struct BoxCells {
  int x{4};  // across the width
  int y{1};  // through the thickness
  int z{16};  // along the length
};

/// Box of size width (x) by thickness (y) by length (z), occupying
/// x in [-w/2, w/2], y in [-t/2, t/2], z in [-L, 0]: the top face is z = 0.
/// Every cell is split into six tets around its main diagonal (Kuhn split),
/// which is conforming across cells. Node (i, j, k) has index
/// i + (cells.x + 1) * (j + (cells.y + 1) * k). Throws InputError on non-positive
/// sizes or cell counts.
TetMesh MakeBoxTetMesh(double width_m, double thickness_m, double length_m, const BoxCells& cells);

/// `half` (on the side x[axis] <= value) and its mirror image in the plane
/// x[axis] = value, as one conforming mesh: vertices within tolerance_m of
/// the plane are moved onto it and shared by both halves (the two sides'
/// faces on the plane are then the same triangles), the mirror's tets are
/// reoriented. The half's vertices come first, then the mirrored ones not
/// on the plane, in the half's order. Throws InputError if a vertex lies beyond the plane.
TetMesh MirrorTetMesh(const TetMesh& half, int axis, double value_m, double tolerance_m);

/// Signed volume of tet t (m^3), positive for a well-oriented tet.
double TetVolume(const TetMesh& mesh, int t);

/// Lumped node masses (#V, kg) of a body of density `density_kg_m3`: a
/// quarter of each tet's mass to each of its nodes.
std::vector<double> LumpedNodeMasses(const TetMesh& mesh, double density_kg_m3);

/// The point of the triangle (a, b, c) nearest p (Ericson, Real-Time
/// Collision Detection, 5.1.5: by the Voronoi region p is in).
Eigen::Vector3d ClosestPointOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                       const Eigen::Vector3d& c);

/// The unique undirected edges of the tets, each as (a, b) with a < b, sorted.
std::vector<std::pair<int, int>> TetEdges(const Eigen::MatrixX4i& T);

}  // namespace softlab
