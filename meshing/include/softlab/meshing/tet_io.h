#pragma once
// Tet-mesh files in the formats simulators read: TetGen .node/.ele/.face
// (0-based, as Bullet's btSoftBodyHelpers::CreateFromTetGenData expects),
// PhysX-style .tet text, Medit .mesh, legacy VTK ASCII (Bullet's
// CreateFromVtkFile) and Gmsh .msh 2.2 ASCII. Written atomically, read back
// with located errors. Schemas and examples: docs/formats.md.

#include <Eigen/Core>
#include <string>

#include "softlab/meshing/surface_io.h"
#include "softlab/meshing/tet_mesh.h"

namespace softlab {

enum class TetFormat { kAuto, kTetgen, kTet, kMedit, kVtk, kGmsh };

/// From "tetgen"/"node", "tet", "mesh"/"medit", "vtk", "msh"/"gmsh", "auto".
TetFormat ParseTetFormat(const std::string& name);
/// From the extension: .node (and .ele), .tet, .mesh, .vtk, .msh.
TetFormat TetFormatOfPath(const std::string& path);

struct TetWriteOptions {
  double metres_per_unit{1.0};           // coordinates written as V / metres_per_unit
  const SurfaceMesh* render{nullptr};    // .tet: add `l` lines for these vertices
};

/// Writes `mesh` to `path` in `format` (kAuto: by extension). kTetgen writes
/// <stem>.node, <stem>.ele and <stem>.face. Every file is written atomically.
void WriteTetMesh(const TetMesh& mesh, const std::string& path, TetFormat format = TetFormat::kAuto,
                  const TetWriteOptions& options = {});

/// Reads a tet mesh (kTetgen: path is the .node or .ele, the other is found
/// beside it), scaling coordinates by metres_per_unit. Throws InputError
/// "path:line: what" on malformed files, indices out of range, or counts the
/// file cannot hold.
TetMesh ReadTetMesh(const std::string& path, TetFormat format = TetFormat::kAuto,
                    double metres_per_unit = 1.0);

/// ReadTetMesh on text already in memory, for every format but kTetgen;
/// `origin` names it in errors and, when `format` is kAuto, gives the format.
TetMesh ParseTetMesh(const std::string& text, const std::string& origin, TetFormat format = TetFormat::kAuto,
                     double metres_per_unit = 1.0);

/// A TetGen mesh from the texts of its .node and .ele files.
TetMesh ParseTetgen(const std::string& node_text, const std::string& node_origin, const std::string& ele_text,
                    const std::string& ele_origin, double metres_per_unit = 1.0);

}  // namespace softlab
