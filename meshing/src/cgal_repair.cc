// CGAL Polygon Mesh Processing and Alpha Wrapping: self-intersection tests and
// surface repair. One of the two translation units that include CGAL.

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/clip.h>
#include <CGAL/Polygon_mesh_processing/orient_polygon_soup.h>
#include <CGAL/Polygon_mesh_processing/orientation.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Polygon_mesh_processing/repair.h>
#include <CGAL/Polygon_mesh_processing/repair_polygon_soup.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Polygon_mesh_processing/stitch_borders.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/alpha_wrap_3.h>

#include <array>
#include <map>
#include <sstream>
#include <vector>

#include "softlab/core/error.h"
#include "softlab/meshing/quality.h"
#include "softlab/meshing/repair.h"
#include "softlab/meshing/surface_check.h"

namespace softlab {
namespace {

namespace PMP = CGAL::Polygon_mesh_processing;
using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;
using Mesh = CGAL::Surface_mesh<Point>;

void ToSoup(const SurfaceMesh& s, std::vector<Point>* points, std::vector<std::vector<std::size_t>>* faces) {
  points->clear();
  faces->clear();
  for (int v = 0; v < s.V.rows(); ++v) points->emplace_back(s.V(v, 0), s.V(v, 1), s.V(v, 2));
  for (int f = 0; f < s.F.rows(); ++f) {
    faces->push_back({std::size_t(s.F(f, 0)), std::size_t(s.F(f, 1)), std::size_t(s.F(f, 2))});
  }
}

Mesh ToMesh(const SurfaceMesh& s) {
  std::vector<Point> points;
  std::vector<std::vector<std::size_t>> faces;
  ToSoup(s, &points, &faces);
  Mesh mesh;
  PMP::polygon_soup_to_polygon_mesh(points, faces, mesh);
  return mesh;
}

SurfaceMesh FromMesh(const Mesh& mesh) {
  SurfaceMesh s;
  std::vector<int> index(mesh.number_of_vertices() + mesh.number_of_removed_vertices(), -1);
  s.V.resize(mesh.number_of_vertices(), 3);
  int next = 0;
  for (Mesh::Vertex_index v : mesh.vertices()) {
    const Point& p = mesh.point(v);
    s.V.row(next) << p.x(), p.y(), p.z();
    index[v.idx()] = next++;
  }
  std::vector<std::array<int, 3>> triangles;
  for (Mesh::Face_index f : mesh.faces()) {
    std::vector<int> corners;
    for (Mesh::Vertex_index v : CGAL::vertices_around_face(mesh.halfedge(f), mesh)) corners.push_back(index[v.idx()]);
    for (size_t k = 1; k + 1 < corners.size(); ++k) triangles.push_back({corners[0], corners[k], corners[k + 1]});
  }
  s.F.resize(triangles.size(), 3);
  for (size_t f = 0; f < triangles.size(); ++f) s.F.row(f) << triangles[f][0], triangles[f][1], triangles[f][2];
  return s;
}

double Diagonal(const SurfaceMesh& s) {
  return (s.V.colwise().maxCoeff() - s.V.colwise().minCoeff()).norm();
}

}  // namespace

int CountSelfIntersections(const SurfaceMesh& surface) {
  const Mesh mesh = ToMesh(surface);
  std::vector<std::pair<Mesh::Face_index, Mesh::Face_index>> pairs;
  PMP::self_intersections(mesh, std::back_inserter(pairs));
  return static_cast<int>(pairs.size());
}

RepairMode ParseRepairMode(const std::string& name) {
  if (name == "none") return RepairMode::kNone;
  if (name == "soup" || name.empty()) return RepairMode::kSoup;
  if (name == "wrap") return RepairMode::kWrap;
  throw InputError("unknown repair '" + name + "' (expected soup or wrap)");
}

SurfaceMesh RepairSurface(const SurfaceMesh& surface, const RepairOptions& options,
                          std::vector<std::string>* changes) {
  std::vector<std::string> ignored;
  if (changes == nullptr) changes = &ignored;
  if (options.mode == RepairMode::kNone) return surface;
  std::vector<Point> points;
  std::vector<std::vector<std::size_t>> faces;
  ToSoup(surface, &points, &faces);

  if (options.mode == RepairMode::kWrap) {
    const double alpha = options.wrap_alpha_m > 0 ? options.wrap_alpha_m : Diagonal(surface) / 20.0;
    const double offset = options.wrap_offset_m > 0 ? options.wrap_offset_m : alpha / 30.0;
    Mesh wrap;
    CGAL::alpha_wrap_3(points, faces, alpha, offset, wrap);
    if (wrap.number_of_faces() == 0) throw InputError("repair: the alpha wrap is empty (try a smaller alpha)");
    changes->push_back("replaced the surface by its alpha wrap (alpha " + std::to_string(alpha) +
                       " m, offset " + std::to_string(offset) + " m): " +
                       std::to_string(wrap.number_of_faces()) + " faces");
    return FromMesh(wrap);
  }

  // Polygon soup: merge, clean, orient, stitch.
  const size_t points_before = points.size(), faces_before = faces.size();
  PMP::repair_polygon_soup(points, faces);
  if (points.size() != points_before) {
    changes->push_back("merged or removed " + std::to_string(points_before - points.size()) + " duplicate or unused points");
  }
  if (faces.size() != faces_before) {
    changes->push_back("removed " + std::to_string(faces_before - faces.size()) + " degenerate or duplicate faces");
  }
  if (faces.empty()) throw InputError("repair: no faces left after removing degenerate ones");
  const size_t points_unoriented = points.size();
  if (!PMP::orient_polygon_soup(points, faces)) {
    changes->push_back("duplicated " + std::to_string(points.size() - points_unoriented) +
                       " points to make the surface manifold");
  }
  Mesh mesh;
  PMP::polygon_soup_to_polygon_mesh(points, faces, mesh);
  const std::size_t stitched = PMP::stitch_borders(mesh);
  if (stitched > 0) changes->push_back("stitched " + std::to_string(stitched) + " border edge pairs");
  if (CGAL::is_closed(mesh) && !PMP::is_outward_oriented(mesh)) {
    PMP::reverse_face_orientations(mesh);
    changes->push_back("reversed the orientation (faces pointed inward)");
  }
  mesh.collect_garbage();
  return FromMesh(mesh);
}

SurfaceMesh ClipSurfaceBelow(const SurfaceMesh& surface, int axis, double value_m) {
  std::ostringstream plane;
  plane << "the plane " << "xyz"[axis] << " = " << value_m * 1e3 << " mm";
  const double low = surface.V.col(axis).minCoeff(), high = surface.V.col(axis).maxCoeff();
  if (!(value_m > low && value_m < high)) {
    std::ostringstream why;
    why << "mesh: " << plane.str() << " does not cut the surface (it spans " << low * 1e3 << " to " << high * 1e3
        << " mm)";
    throw InputError(why.str());
  }
  Mesh mesh = ToMesh(surface);
  Kernel::Vector_3 normal(axis == 0 ? 1 : 0, axis == 1 ? 1 : 0, axis == 2 ? 1 : 0);
  const Kernel::Plane_3 cut(normal.x(), normal.y(), normal.z(), -value_m);  // keeps its negative side
  if (!PMP::clip(mesh, cut, CGAL::parameters::clip_volume(true)) || mesh.number_of_faces() == 0) {
    throw InputError("mesh: could not cut the surface with " + plane.str());
  }
  mesh.collect_garbage();
  SurfaceMesh cut_surface = FromMesh(mesh);
  // The cut's vertices exactly on the plane, so the mirrored halves share
  // them; where the plane meets an earlier cut's vertices CGAL leaves copies
  // of them, welded here with the triangles between copies dropped.
  const double tolerance = 1e-9 * Diagonal(surface);
  for (int v = 0; v < cut_surface.V.rows(); ++v) {
    if (std::abs(cut_surface.V(v, axis) - value_m) <= tolerance) cut_surface.V(v, axis) = value_m;
  }
  // Welded within the tolerance: a hash grid of cells of that size, each
  // vertex matched against the kept ones in its cell and the 26 around it.
  std::map<std::array<long, 3>, std::vector<int>> grid;
  std::vector<int> weld(cut_surface.V.rows());
  std::vector<Eigen::Vector3d> kept;
  for (int v = 0; v < cut_surface.V.rows(); ++v) {
    const Eigen::Vector3d p = cut_surface.V.row(v).transpose();
    std::array<long, 3> cell;
    for (int k = 0; k < 3; ++k) cell[k] = static_cast<long>(std::floor(p[k] / tolerance));
    int match = -1;
    for (int n = 0; n < 27 && match < 0; ++n) {
      const std::array<long, 3> near = {cell[0] + n % 3 - 1, cell[1] + n / 3 % 3 - 1, cell[2] + n / 9 - 1};
      const auto found = grid.find(near);
      if (found == grid.end()) continue;
      for (int k : found->second) {
        if ((kept[k] - p).norm() <= tolerance) match = k;
      }
    }
    if (match < 0) {
      match = static_cast<int>(kept.size());
      kept.push_back(p);
      grid[cell].push_back(match);
    }
    weld[v] = match;
  }
  SurfaceMesh half;
  half.V.resize(static_cast<int>(kept.size()), 3);
  for (size_t v = 0; v < kept.size(); ++v) half.V.row(v) = kept[v].transpose();
  std::vector<Eigen::Vector3i> faces;
  for (int f = 0; f < cut_surface.F.rows(); ++f) {
    const Eigen::Vector3i c(weld[cut_surface.F(f, 0)], weld[cut_surface.F(f, 1)], weld[cut_surface.F(f, 2)]);
    if (c[0] != c[1] && c[1] != c[2] && c[0] != c[2]) faces.push_back(c);
  }
  half.F.resize(static_cast<int>(faces.size()), 3);
  for (size_t f = 0; f < faces.size(); ++f) half.F.row(f) = faces[f].transpose();
  return half;
}

}  // namespace softlab
