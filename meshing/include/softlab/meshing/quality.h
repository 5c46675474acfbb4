#pragma once
// Tet-mesh quality: dihedral angles, radius-edge ratios, slivers, inverted tets
// and volume against the surface it came from. Printed by `softlab mesh` as a
// table and written with --report as JSON ("format": "softlab.mesh-quality/1").

#include <string>
#include <vector>

#include "softlab/meshing/surface_io.h"
#include "softlab/meshing/tet_mesh.h"

namespace softlab {

struct TetQuality {
  int vertices{0};
  int tets{0};
  int boundary_faces{0};
  double min_dihedral_deg{0.0};
  double max_dihedral_deg{0.0};
  double max_radius_edge_ratio{0.0};   // circumradius / shortest edge; regular tet 0.612
  double mean_radius_edge_ratio{0.0};
  int slivers_below_10deg{0};          // tets with a dihedral angle under 10 degrees
  int tets_below_15deg{0};             // ... under 15 degrees
  std::vector<int> min_dihedral_histogram;  // tets by their smallest dihedral angle: [0, 5), [5, 10), ...
                                            // [85, 90] degrees
  int inverted_tets{0};                // tets with non-positive volume
  double mesh_volume_m3{0.0};
  double surface_volume_m3{0.0};       // enclosed by the input surface
  double volume_error_percent{0.0};    // 100 (mesh - surface) / surface
  double seconds{0.0};                 // meshing wall time

  /// A short aligned table, one quantity per line.
  std::string Table() const;
  /// JSON with every field above.
  std::string Json() const;
};

/// Measures `mesh`; `surface_volume_m3` is the volume the input surface encloses.
TetQuality MeasureQuality(const TetMesh& mesh, double surface_volume_m3);

/// Volume enclosed by a closed, outward-oriented triangle surface (m^3), by the
/// divergence theorem; negative for an inward-facing one.
double EnclosedVolume(const SurfaceMesh& surface);

/// The six dihedral angles of tet t (degrees), and its radius-edge ratio.
void TetAngles(const TetMesh& mesh, int t, double dihedral_deg[6], double* radius_edge_ratio);

}  // namespace softlab
