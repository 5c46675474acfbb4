#pragma once
// Reading CAD surface exports (OBJ, OFF, STL ASCII and binary, PLY ASCII and
// binary) into one triangle soup in metres. The input edge of `softlab mesh`:
// every reader reports the file, the line (or byte offset) and what is wrong,
// and never sizes an allocation from a header field the file cannot back.

#include <Eigen/Core>
#include <string>

namespace softlab {

/// A triangle surface as read: positions and faces, polygons fan-triangulated.
struct SurfaceMesh {
  Eigen::MatrixX3d V;  // #V by 3 vertex positions (m)
  Eigen::MatrixX3i F;  // #F by 3 vertex indices into V
};

enum class SurfaceFormat { kAuto, kObj, kOff, kStl, kPly };

/// Format from a name ("obj", "off", "stl", "ply", "auto"); InputError otherwise.
SurfaceFormat ParseSurfaceFormat(const std::string& name);

/// Format from the file's extension (case-insensitive); InputError if unknown.
SurfaceFormat SurfaceFormatOfPath(const std::string& path);

/// Reads `path`; coordinates are multiplied by `metres_per_unit` (1e-3 for a
/// millimetre file). Throws InputError "path:line: what" on unreadable input:
/// a missing file, an empty file, malformed or non-finite numbers, face
/// indices out of range, faces with fewer than three vertices, a truncated
/// binary file.
SurfaceMesh ReadSurface(const std::string& path, SurfaceFormat format = SurfaceFormat::kAuto,
                        double metres_per_unit = 1.0);

/// ReadSurface on bytes already in memory; `origin` names them in errors and,
/// when `format` is kAuto, gives the format by its extension.
SurfaceMesh ParseSurface(const std::string& bytes, const std::string& origin,
                         SurfaceFormat format = SurfaceFormat::kAuto, double metres_per_unit = 1.0);

/// Wavefront OBJ text of `surface`: a `# comment` line per line of
/// `comment`, then `v` lines with coordinates V / metres_per_unit (full
/// precision) and 1-based `f` lines.
std::string ObjText(const SurfaceMesh& surface, double metres_per_unit, const std::string& comment);

}  // namespace softlab
