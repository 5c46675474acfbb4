#pragma once
// Surface repair before meshing (CGAL Polygon Mesh Processing and Alpha
// Wrapping). kSoup fixes what a polygon soup can lose in export: duplicate
// points and faces, degenerate faces, inconsistent orientation, unstitched
// borders, inward orientation. kWrap replaces the surface by a watertight,
// manifold wrap at a chosen distance, for what kSoup cannot fix (holes,
// self-intersections).

#include <string>
#include <vector>

#include "softlab/meshing/surface_io.h"

namespace softlab {

enum class RepairMode { kNone, kSoup, kWrap };

/// "none", "soup" (also ""), "wrap"; InputError otherwise.
RepairMode ParseRepairMode(const std::string& name);

struct RepairOptions {
  RepairMode mode{RepairMode::kSoup};
  double wrap_alpha_m{0.0};   // wrap: largest gap the wrap will not enter (m); 0 = diagonal / 20
  double wrap_offset_m{0.0};  // wrap: distance of the wrap from the input (m); 0 = alpha / 30
};

/// Repairs `surface`, listing in *changes what was done ("merged 12 duplicate
/// points", "reversed orientation", ...). Throws InputError if the result has
/// no faces.
SurfaceMesh RepairSurface(const SurfaceMesh& surface, const RepairOptions& options,
                          std::vector<std::string>* changes);

/// The part of `surface` (closed, manifold, outward) where x[axis] <= value,
/// closed by its cut with the plane x[axis] = value (CGAL's clip). Throws
/// InputError, naming the plane in millimetres, if the plane misses the
/// surface (nothing would be cut off or nothing left).
SurfaceMesh ClipSurfaceBelow(const SurfaceMesh& surface, int axis, double value_m);

}  // namespace softlab
