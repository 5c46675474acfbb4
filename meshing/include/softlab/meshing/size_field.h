#pragma once
// A mesh size that varies in space: a base size, finer near chosen regions
// (a box, or a plane), growing linearly with the distance from each, as
// Gmsh's Distance and Threshold fields do:
//   h(p) = min(h_base, min_i (h_i + g_i d_i(p))),
// d_i the distance from region i (0 inside a box), g_i its grading (how much
// the size grows per unit distance). MeshSurface (tet_mesher.h) hands it to
// CGAL as the edge, facet and cell size. Used by `softlab mesh --refine`.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "softlab/meshing/surface_io.h"

namespace softlab {

struct SizeRegion {
  enum class Shape { kBox, kPlane };
  Shape shape{Shape::kBox};
  Eigen::Vector3d low_m{Eigen::Vector3d::Zero()};   // kBox: its corners (m)
  Eigen::Vector3d high_m{Eigen::Vector3d::Zero()};
  int axis{2};                                      // kPlane: the plane x[axis] = offset_m
  double offset_m{0.0};
  double size_m{0.0};                               // the size in the region (m)
  double grading{0.5};                              // size growth per unit distance from it (m/m)

  /// The distance of p from the region (m; 0 inside a box).
  double Distance(const Eigen::Vector3d& p) const;
  /// "box [0, 0, 0] to [140, 20, 2] mm, 1.5 mm, grading 0.5" (millimetres).
  std::string Describe() const;
  bool IsValid(std::string* error) const;
};

/// The size at p (m), given the base size: min(base, min_i (h_i + g_i d_i)).
double SizeAt(double base_size_m, const std::vector<SizeRegion>& regions, const Eigen::Vector3d& p);

/// Parses `--refine` specs: "box:X0,Y0,Z0,X1,Y1,Z1:SIZE[:GRADING]" or
/// "plane:AXIS=VALUE:SIZE[:GRADING]" (AXIS one of x, y, z). Coordinates are
/// in the input's units (metres_per_unit); SIZE is a length with its unit
/// ("2mm"); GRADING is dimensionless (default 0.5). Throws InputError
/// "<what>: '<spec>': what is wrong".
SizeRegion ParseSizeRegion(const std::string& spec, double metres_per_unit, const std::string& what);

/// A plane x[axis] = value_m: a mirror plane of `softlab mesh --mirror`.
struct AxisPlane {
  int axis{0};
  double value_m{0.0};
};

/// Parses "AXIS=VALUE" (AXIS one of x, y, z; VALUE in the input's units), as
/// in --refine's planes. InputError "<what>: '<spec>': what is wrong".
AxisPlane ParseAxisPlane(const std::string& spec, double metres_per_unit, const std::string& what);

/// The tets a mesh of `surface` (closed) with this size field is expected to
/// have: its volume times the mean over its bounding box of 1 / (c h^3), c
/// the volume per tet CGAL's meshes have at size h (0.18 h^3, measured on
/// the caterpillar and a cube; within a factor of two of the count).
double EstimateTetCount(const SurfaceMesh& surface, double base_size_m, const std::vector<SizeRegion>& regions);

}  // namespace softlab
