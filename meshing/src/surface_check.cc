#include "softlab/meshing/surface_check.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <numeric>
#include <vector>

#include "softlab/meshing/quality.h"

namespace softlab {

bool SurfaceDefects::ok() const {
  return degenerate_faces == 0 && duplicate_faces == 0 && boundary_edges == 0 &&
         nonmanifold_edges == 0 && nonmanifold_vertices == 0 && inconsistent_edges == 0 &&
         self_intersections <= 0 && volume_m3 > 0;
}

std::string SurfaceDefects::Describe() const {
  std::vector<std::string> parts;
  auto add = [&parts](int count, const std::string& what) {
    if (count > 0) parts.push_back(std::to_string(count) + " " + what);
  };
  add(degenerate_faces, "degenerate faces");
  add(duplicate_faces, "duplicate faces");
  add(boundary_edges, "boundary edges (the surface is open)");
  add(nonmanifold_edges, "non-manifold edges");
  add(nonmanifold_vertices, "non-manifold vertices");
  add(inconsistent_edges, "inconsistently oriented edges");
  add(self_intersections, "pairs of self-intersecting faces");
  const bool combinatorial_ok = parts.empty();
  if (combinatorial_ok && volume_m3 < 0) parts.push_back("faces point inward (enclosed volume " + std::to_string(volume_m3) + " m^3)");
  if (combinatorial_ok && volume_m3 == 0) parts.push_back("zero enclosed volume");
  std::string text;
  for (const std::string& part : parts) text += (text.empty() ? "" : "; ") + part;
  return text;
}

SurfaceDefects CheckSurface(const SurfaceMesh& s, bool count_self_intersections) {
  SurfaceDefects d;
  const int num_vertices = static_cast<int>(s.V.rows());
  if (num_vertices > 0) {
    d.bounding_diagonal_m = (s.V.colwise().maxCoeff() - s.V.colwise().minCoeff()).norm();
  }
  const double area_floor = 1e-14 * d.bounding_diagonal_m * d.bounding_diagonal_m;

  // Faces: degenerate and duplicate.
  std::vector<char> used(num_vertices, 0);
  std::vector<std::array<int, 3>> sorted_faces;
  for (int f = 0; f < s.F.rows(); ++f) {
    const int a = s.F(f, 0), b = s.F(f, 1), c = s.F(f, 2);
    used[a] = used[b] = used[c] = 1;
    const Eigen::Vector3d pa = s.V.row(a), pb = s.V.row(b), pc = s.V.row(c);
    if (a == b || b == c || a == c || (pb - pa).cross(pc - pa).norm() <= area_floor) {
      ++d.degenerate_faces;
    }
    std::array<int, 3> key = {a, b, c};
    std::sort(key.begin(), key.end());
    sorted_faces.push_back(key);
  }
  std::sort(sorted_faces.begin(), sorted_faces.end());
  for (size_t i = 1; i < sorted_faces.size(); ++i) d.duplicate_faces += sorted_faces[i] == sorted_faces[i - 1];
  d.unused_vertices = static_cast<int>(std::count(used.begin(), used.end(), 0));

  // Edges: how often each is used, and in which direction.
  struct EdgeUse {
    int forward{0};   // as (min, max)
    int backward{0};  // as (max, min)
  };
  std::map<std::pair<int, int>, EdgeUse> edges;
  for (int f = 0; f < s.F.rows(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const int a = s.F(f, k), b = s.F(f, (k + 1) % 3);
      if (a == b) continue;
      EdgeUse& use = edges[{std::min(a, b), std::max(a, b)}];
      (a < b ? use.forward : use.backward) += 1;
    }
  }
  for (const auto& [edge, use] : edges) {
    const int count = use.forward + use.backward;
    if (count == 1) ++d.boundary_edges;
    if (count > 2) ++d.nonmanifold_edges;
    if (count == 2 && use.forward != 1) ++d.inconsistent_edges;
  }

  // Vertices: the faces around each must form one fan (connected through edges).
  std::vector<std::vector<int>> faces_of(num_vertices);
  for (int f = 0; f < s.F.rows(); ++f) {
    for (int k = 0; k < 3; ++k) faces_of[s.F(f, k)].push_back(f);
  }
  for (int v = 0; v < num_vertices; ++v) {
    const std::vector<int>& around = faces_of[v];
    if (around.size() < 2) continue;
    std::vector<int> parent(around.size());
    std::iota(parent.begin(), parent.end(), 0);
    auto find = [&parent](int i) {
      while (parent[i] != i) i = parent[i] = parent[parent[i]];
      return i;
    };
    // Two faces around v are adjacent when they share v's other edge endpoint.
    std::map<int, int> first_face_with;
    for (size_t i = 0; i < around.size(); ++i) {
      for (int k = 0; k < 3; ++k) {
        const int w = s.F(around[i], k);
        if (w == v) continue;
        const auto [it, inserted] = first_face_with.emplace(w, static_cast<int>(i));
        if (!inserted) parent[find(static_cast<int>(i))] = find(it->second);
      }
    }
    int fans = 0;
    for (size_t i = 0; i < around.size(); ++i) fans += find(static_cast<int>(i)) == static_cast<int>(i);
    if (fans > 1) ++d.nonmanifold_vertices;
  }

  d.volume_m3 = EnclosedVolume(s);
  const double cube = d.bounding_diagonal_m * d.bounding_diagonal_m * d.bounding_diagonal_m;
  if (std::abs(d.volume_m3) <= 1e-9 * cube) d.volume_m3 = 0.0;  // flat: nothing to mesh
  const bool closed_manifold = d.degenerate_faces == 0 && d.duplicate_faces == 0 &&
                               d.boundary_edges == 0 && d.nonmanifold_edges == 0 &&
                               d.nonmanifold_vertices == 0 && d.inconsistent_edges == 0;
  if (closed_manifold && count_self_intersections) d.self_intersections = CountSelfIntersections(s);
  return d;
}

}  // namespace softlab
