#pragma once
// The sharp feature curves of a surface, as softlab mesh protects them: the
// edges where the two faces' normals differ by more than the feature angle,
// chained into polylines that meet only at their ends. A crease shorter in
// all than the mesh size is left out: one element cannot follow it, and its
// protecting balls, smaller than the elements around them, leave slivers
// that perturbation cannot lift (a scanned elephant has 71 such creases at
// 60 degrees, 66 of them shorter than a twentieth of its diagonal; a CAD
// part's creases join into long curves). Plain geometry, no CGAL.

#include <Eigen/Core>
#include <vector>

#include "softlab/meshing/surface_io.h"
#include "softlab/meshing/tet_mesh.h"

namespace softlab {

struct FeatureCurves {
  std::vector<std::vector<Eigen::Vector3d>> polylines;  // kept; a closed curve repeats its first point last
  std::vector<std::vector<int>> incident_patches;       // each polyline's patches, ascending
  std::vector<int> face_patch;  // each face's patch, from 1: the faces the kept creases separate
  int sharp_edges{0};      // input edges sharper than the angle
  int creases{0};          // connected sets of them
  int dropped_creases{0};  // shorter than the minimum length in all, left out
  int dropped_edges{0};
};

/// The sharp edges of a closed manifold surface (normals differing by more
/// than `angle_deg`), as polylines split where three or more meet or one
/// ends; connected creases shorter than `min_length_m` in total are left
/// out. The same surface gives the same polylines in the same order.
FeatureCurves SharpFeatureCurves(const SurfaceMesh& surface, double angle_deg, double min_length_m);

/// Flags (#V) for the vertices of `mesh` within `tolerance_m` of a polyline:
/// the ones a mesh of protected features must keep in place.
std::vector<char> VerticesOnPolylines(const TetMesh& mesh, const std::vector<std::vector<Eigen::Vector3d>>& polylines,
                                      double tolerance_m);

/// The largest distance (m) from the polylines (their vertices and the
/// midpoints of their segments) to the nearest edge of a boundary face of
/// `mesh`: how far the mesh's edges stray from the features it kept. 0 when
/// there are no polylines.
double FeatureDistance(const std::vector<std::vector<Eigen::Vector3d>>& polylines, const TetMesh& mesh);

}  // namespace softlab
