#pragma once
// What is wrong with a surface before it is meshed. CGAL's mesher crashes on
// open input and produces garbage from self-intersecting or inward-facing
// surfaces, so `softlab mesh` refuses them with a message that names each defect
// and its count, and suggests --repair where it would help.

#include <string>

#include "softlab/meshing/surface_io.h"

namespace softlab {

struct SurfaceDefects {
  int degenerate_faces{0};       // a repeated corner or (near) zero area
  int duplicate_faces{0};        // the same three vertices as another face
  int boundary_edges{0};         // edges used by one face: the surface is open
  int nonmanifold_edges{0};      // edges used by more than two faces
  int nonmanifold_vertices{0};   // vertices whose faces form more than one fan
  int inconsistent_edges{0};     // edges whose two faces disagree in orientation
  int unused_vertices{0};        // not a defect for meshing; reported, then ignored
  int self_intersections{-1};    // intersecting face pairs; -1 = not checked
  double volume_m3{0.0};         // enclosed volume (negative when facing inward; 0 when
                                 // below 1e-9 x diagonal^3)
  double bounding_diagonal_m{0.0};

  /// True when the surface can be meshed as it is.
  bool ok() const;
  /// "open boundary: 12 boundary edges; ...", naming every defect found.
  std::string Describe() const;
};

/// Combinatorial and geometric checks; self-intersections are counted with
/// CGAL when asked and the surface is closed and manifold (otherwise -1).
SurfaceDefects CheckSurface(const SurfaceMesh& surface, bool count_self_intersections = true);

/// Pairs of faces that intersect other than at shared vertices or edges
/// (CGAL). Requires a closed, manifold, consistently oriented surface.
int CountSelfIntersections(const SurfaceMesh& surface);

}  // namespace softlab
