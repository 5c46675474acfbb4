#pragma once
// Tetrahedral meshing of a closed surface with CGAL's 3D mesh generator
// (Mesh_3): the polyhedral domain with its sharp features protected (the
// creases of features.h, at least a tenth of the body long), sizing
// from one length or a size field (size_field.h), and the optimisers. Sequential, with a fixed random seed:
// the same input and options give the same mesh in a fresh process (as each
// `softlab mesh` is). CGAL orders some of its work by memory address, so a
// second call in the same process may give a different, equally valid mesh.
// The surface must pass CheckSurface.

#include <string>
#include <vector>

#include "softlab/meshing/size_field.h"
#include "softlab/meshing/surface_io.h"
#include "softlab/meshing/tet_mesh.h"

namespace softlab {

struct MeshingOptions {
  double size_m{0.0};               // target edge, facet and cell size (m); 0 = DefaultMeshSize
  double facet_distance_m{0.0};     // surface approximation bound (m); 0 = size / 20
  double feature_angle_deg{60.0};   // edges sharper than this are protected (features.h)
  bool protect_features{true};
  double min_feature_length_m{0.0}; // creases shorter than this in all are not; 0 = DefaultMinFeatureLength
  double facet_angle_deg{25.0};     // lower bound on surface triangle angles
  double radius_edge_ratio{2.0};    // upper bound on cell circumradius / shortest edge
  bool odt{false};                  // ODT smoothing
  bool lloyd{false};                // Lloyd smoothing
  bool perturb{false};              // CGAL's sliver perturbation (ImproveSlivers does better, faster)
  bool exude{true};                 // sliver exudation
  double sliver_bound_deg{12.0};    // perturbation aims for dihedral angles above this, exudation for
                                    // at least 20 degrees
  bool peel{true};                  // then remove boundary slivers below it or 15 degrees (PeelBoundarySlivers)
  bool improve{true};               // then move the vertices of tets under 15 degrees (ImproveSlivers; on the
                                    // surface for boundary vertices, those on protected features kept)
  unsigned seed{0};                 // CGAL random seed
  std::vector<SizeRegion> refine;   // finer near these regions (size_field.h); size_m is the base size
                                    // away from them, and the facet distance follows the local size
  double max_tets{4e6};             // refused before meshing when EstimateTetCount exceeds this
  std::vector<AxisPlane> mirror;    // mesh the part below every plane (x[axis] <= value), then reflect it in
                                    // each, last first: a mesh as symmetric as the surface is meant to be

  /// True if usable; otherwise false with the reason.
  bool IsValid(std::string* error) const;
};

struct MeshingSummary {
  double size_m{0.0};            // the sizes actually used (the base size, with --refine)
  double estimated_tets{0.0};    // EstimateTetCount, before meshing
  double facet_distance_m{0.0};
  int feature_edges{0};          // mesh edges on protected features
  double min_feature_length_m{0.0};
  int feature_creases{0};        // the input's creases sharper than the feature angle
  int dropped_creases{0};        // of them, shorter than the minimum feature length: not protected
  double feature_distance_m{0.0};  // the largest distance of a kept feature from the mesh's boundary edges
  double crease_distance_m{0.0};   // ... of any crease sharper than the feature angle, the short ones too
  int flipped_tets{0};           // reoriented to positive volume
  int peeled_slivers{0};         // boundary slivers removed
  int improving_moves{0};        // vertex moves ImproveSlivers kept
  int removed_vertices{0};       // unused by any tet, removed
  double seconds{0.0};
};

/// The size used when none is given: min(bounding diagonal / 20, volume /
/// (2 area)), so thin parts (a tube, a sheet) get several elements across.
double DefaultMeshSize(const SurfaceMesh& surface);

/// The shortest crease protected when none is given: max(size, bounding
/// diagonal / 10). A crease shorter than that is surface detail (a scan's
/// facets), not a feature edge: protecting it leaves slivers beside it.
double DefaultMinFeatureLength(const SurfaceMesh& surface, double size_m);

/// Meshes the inside of `surface` (closed, manifold, outward). Throws
/// InputError if the options are invalid, if the size field's estimated tet
/// count is above options.max_tets (quoting the estimate), if a mirror plane
/// does not cut the surface or the mirrored mesh's volume or extent differs
/// from the surface's by more than 1% (the surface is not symmetric), if the surface is open,
/// non-manifold, degenerate or inward (checked here too: CGAL would crash), or
/// if CGAL produces no tets. Self-intersections are the caller's to check.
TetMesh MeshSurface(const SurfaceMesh& surface, const MeshingOptions& options,
                    MeshingSummary* summary = nullptr);

}  // namespace softlab
