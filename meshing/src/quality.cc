#include "softlab/meshing/quality.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <nlohmann/json.hpp>

namespace softlab {

double EnclosedVolume(const SurfaceMesh& surface) {
  double volume = 0.0;
  for (int f = 0; f < surface.F.rows(); ++f) {
    const Eigen::Vector3d a = surface.V.row(surface.F(f, 0));
    const Eigen::Vector3d b = surface.V.row(surface.F(f, 1));
    const Eigen::Vector3d c = surface.V.row(surface.F(f, 2));
    volume += a.dot(b.cross(c)) / 6.0;
  }
  return volume;
}

void TetAngles(const TetMesh& mesh, int t, double dihedral_deg[6], double* radius_edge_ratio) {
  Eigen::Vector3d p[4];
  for (int c = 0; c < 4; ++c) p[c] = mesh.V.row(mesh.T(t, c));
  // Dihedral angle at edge (i, j): the angle between the two faces through it,
  // measured between the other two corners projected perpendicular to the edge.
  static const int kEdges[6][4] = {{0, 1, 2, 3}, {0, 2, 1, 3}, {0, 3, 1, 2},
                                   {1, 2, 0, 3}, {1, 3, 0, 2}, {2, 3, 0, 1}};
  double shortest = std::numeric_limits<double>::infinity();
  for (int e = 0; e < 6; ++e) {
    const Eigen::Vector3d edge = p[kEdges[e][1]] - p[kEdges[e][0]];
    shortest = std::min(shortest, edge.norm());
    const Eigen::Vector3d axis = edge.normalized();
    Eigen::Vector3d u = p[kEdges[e][2]] - p[kEdges[e][0]];
    Eigen::Vector3d v = p[kEdges[e][3]] - p[kEdges[e][0]];
    u -= u.dot(axis) * axis;
    v -= v.dot(axis) * axis;
    const double cosine = std::clamp(u.dot(v) / (u.norm() * v.norm()), -1.0, 1.0);
    dihedral_deg[e] = std::acos(cosine) * 180.0 / M_PI;
  }
  // Circumradius from the corner at p0: |a^2 (b x c) + b^2 (c x a) + c^2 (a x b)| / (2 a.(b x c)).
  const Eigen::Vector3d a = p[1] - p[0], b = p[2] - p[0], c = p[3] - p[0];
  const double six_volume = a.dot(b.cross(c));
  const Eigen::Vector3d numerator =
      a.squaredNorm() * b.cross(c) + b.squaredNorm() * c.cross(a) + c.squaredNorm() * a.cross(b);
  const double radius = numerator.norm() / (2.0 * std::abs(six_volume));
  *radius_edge_ratio = radius / shortest;
}

TetQuality MeasureQuality(const TetMesh& mesh, double surface_volume_m3) {
  TetQuality q;
  q.vertices = static_cast<int>(mesh.V.rows());
  q.tets = static_cast<int>(mesh.T.rows());
  q.boundary_faces = static_cast<int>(BoundaryFaces(mesh.T).rows());
  q.min_dihedral_deg = q.tets > 0 ? 180.0 : 0.0;
  q.min_dihedral_histogram.assign(18, 0);  // a tet's smallest dihedral angle is at most 70.5 degrees
  double ratio_sum = 0.0;
  for (int t = 0; t < mesh.T.rows(); ++t) {
    const double volume = TetVolume(mesh, t);
    q.mesh_volume_m3 += volume;
    if (!(volume > 0)) ++q.inverted_tets;
    double angles[6], ratio = 0.0;
    TetAngles(mesh, t, angles, &ratio);
    const double smallest = *std::min_element(angles, angles + 6);
    q.min_dihedral_deg = std::min(q.min_dihedral_deg, smallest);
    q.max_dihedral_deg = std::max(q.max_dihedral_deg, *std::max_element(angles, angles + 6));
    if (smallest < 10.0) ++q.slivers_below_10deg;
    if (smallest < 15.0) ++q.tets_below_15deg;
    ++q.min_dihedral_histogram[std::clamp(static_cast<int>(smallest / 5.0), 0, 17)];
    q.max_radius_edge_ratio = std::max(q.max_radius_edge_ratio, ratio);
    ratio_sum += ratio;
  }
  q.mean_radius_edge_ratio = q.tets > 0 ? ratio_sum / q.tets : 0.0;
  q.surface_volume_m3 = surface_volume_m3;
  q.volume_error_percent =
      surface_volume_m3 != 0 ? 100.0 * (q.mesh_volume_m3 - surface_volume_m3) / surface_volume_m3
                             : 0.0;
  return q;
}

std::string TetQuality::Table() const {
  char buffer[1024];
  std::snprintf(buffer, sizeof(buffer),
                "  vertices              %d\n"
                "  tets                  %d\n"
                "  boundary faces        %d\n"
                "  dihedral angles       %.2f to %.2f deg\n"
                "  radius-edge ratio     max %.3f, mean %.3f\n"
                "  slivers (< 10 deg)    %d (%.3f%%; under 15 deg: %d, %.3f%%)\n"
                "  inverted tets         %d\n"
                "  volume                %.6g m^3 (surface %.6g m^3, %+.3f%%)\n"
                "  time                  %.2f s\n",
                vertices, tets, boundary_faces, min_dihedral_deg, max_dihedral_deg,
                max_radius_edge_ratio, mean_radius_edge_ratio, slivers_below_10deg,
                tets > 0 ? 100.0 * slivers_below_10deg / tets : 0.0, tets_below_15deg,
                tets > 0 ? 100.0 * tets_below_15deg / tets : 0.0, inverted_tets,
                mesh_volume_m3, surface_volume_m3, volume_error_percent, seconds);
  return buffer;
}

std::string TetQuality::Json() const {
  const nlohmann::ordered_json json = {{"format", "softlab.mesh-quality/1"},
                                       {"vertices", vertices},
                                       {"tets", tets},
                                       {"boundary_faces", boundary_faces},
                                       {"min_dihedral_deg", min_dihedral_deg},
                                       {"max_dihedral_deg", max_dihedral_deg},
                                       {"max_radius_edge_ratio", max_radius_edge_ratio},
                                       {"mean_radius_edge_ratio", mean_radius_edge_ratio},
                                       {"slivers_below_10deg", slivers_below_10deg},
                                       {"tets_below_15deg", tets_below_15deg},
                                       {"min_dihedral_histogram_5deg", min_dihedral_histogram},
                                       {"inverted_tets", inverted_tets},
                                       {"mesh_volume_m3", mesh_volume_m3},
                                       {"surface_volume_m3", surface_volume_m3},
                                       {"volume_error_percent", volume_error_percent},
                                       {"seconds", seconds}};
  return json.dump(2) + "\n";
}

}  // namespace softlab
