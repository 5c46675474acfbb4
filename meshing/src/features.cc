#include "softlab/meshing/features.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <utility>

namespace softlab {
namespace {

using Edge = std::pair<int, int>;  // vertex indices, smaller first

Edge Key(int a, int b) { return a < b ? Edge(a, b) : Edge(b, a); }

int Root(std::vector<int>* parent, int i) {
  while ((*parent)[i] != i) i = (*parent)[i] = (*parent)[(*parent)[i]];
  return i;
}

double SegmentDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const Eigen::Vector3d ab = b - a;
  const double length2 = ab.squaredNorm();
  const double t = length2 > 0 ? std::clamp((p - a).dot(ab) / length2, 0.0, 1.0) : 0.0;
  return (a + t * ab - p).norm();
}

}  // namespace

FeatureCurves SharpFeatureCurves(const SurfaceMesh& surface, double angle_deg, double min_length_m) {
  FeatureCurves curves;
  // Each edge's faces, in the order of the faces.
  std::map<Edge, std::vector<int>> faces_of;
  for (int f = 0; f < surface.F.rows(); ++f) {
    for (int c = 0; c < 3; ++c) faces_of[Key(surface.F(f, c), surface.F(f, (c + 1) % 3))].push_back(f);
  }
  auto normal = [&](int f) {
    const Eigen::Vector3d a = surface.V.row(surface.F(f, 0)), b = surface.V.row(surface.F(f, 1)),
                          c = surface.V.row(surface.F(f, 2));
    return (b - a).cross(c - a).normalized().eval();
  };
  const double cosine = std::cos(angle_deg * M_PI / 180.0);
  std::vector<Edge> sharp;  // sorted, as the map is
  for (const auto& [edge, faces] : faces_of) {
    if (faces.size() == 2 && normal(faces[0]).dot(normal(faces[1])) < cosine) sharp.push_back(edge);
  }
  curves.sharp_edges = static_cast<int>(sharp.size());

  // Creases: connected sets of sharp edges, and their lengths.
  const int n = static_cast<int>(surface.V.rows());
  std::vector<int> parent(n);
  std::iota(parent.begin(), parent.end(), 0);
  for (const Edge& e : sharp) parent[Root(&parent, e.first)] = Root(&parent, e.second);
  std::map<int, double> length;
  for (const Edge& e : sharp) {
    length[Root(&parent, e.first)] += (surface.V.row(e.first) - surface.V.row(e.second)).norm();
  }
  curves.creases = static_cast<int>(length.size());
  std::vector<Edge> kept;
  for (const Edge& e : sharp) {
    if (length[Root(&parent, e.first)] >= min_length_m) {
      kept.push_back(e);
    } else {
      ++curves.dropped_edges;
    }
  }
  for (const auto& [root, total] : length) curves.dropped_creases += total < min_length_m;

  // Polylines: walks from every corner, then the closed curves left.
  std::map<int, std::vector<int>> next;  // each vertex's kept neighbours, ascending
  for (const Edge& e : kept) {
    next[e.first].push_back(e.second);
    next[e.second].push_back(e.first);
  }
  for (auto& [v, around] : next) std::sort(around.begin(), around.end());
  // Polylines end where one ends, where three or more meet, and where one
  // turns by 90 degrees or more (the angle at the vertex not obtuse).
  auto corner = [&](int v) {
    const std::vector<int>& around = next[v];
    if (around.size() != 2) return true;
    const Eigen::Vector3d p = surface.V.row(v);
    return (surface.V.row(around[0]).transpose() - p).dot(surface.V.row(around[1]).transpose() - p) >= 0;
  };
  std::map<Edge, bool> used;
  // Patches: the faces flood-filled across every edge but the kept ones.
  std::map<Edge, bool> is_kept;
  for (const Edge& e : kept) is_kept[e] = true;
  curves.face_patch.assign(surface.F.rows(), 0);
  int patches = 0;
  for (int seed = 0; seed < surface.F.rows(); ++seed) {
    if (curves.face_patch[seed] != 0) continue;
    curves.face_patch[seed] = ++patches;
    std::vector<int> stack = {seed};
    while (!stack.empty()) {
      const int f = stack.back();
      stack.pop_back();
      for (int c = 0; c < 3; ++c) {
        const Edge e = Key(surface.F(f, c), surface.F(f, (c + 1) % 3));
        if (is_kept.count(e)) continue;
        for (int g : faces_of[e]) {
          if (curves.face_patch[g] == 0) {
            curves.face_patch[g] = patches;
            stack.push_back(g);
          }
        }
      }
    }
  }
  auto walk = [&](int from, int to) {
    std::vector<Eigen::Vector3d> line = {surface.V.row(from).transpose()};
    std::vector<int> incident;
    auto add_edge = [&](int a, int b) {
      for (int f : faces_of[Key(a, b)]) incident.push_back(curves.face_patch[f]);
    };
    int previous = from, at = to;
    used[Key(from, to)] = true;
    add_edge(from, to);
    for (;;) {
      line.push_back(surface.V.row(at).transpose());
      const std::vector<int>& around = next[at];
      if (corner(at) || at == from) break;
      const int following = around[0] == previous ? around[1] : around[0];
      if (used[Key(at, following)]) break;
      used[Key(at, following)] = true;
      add_edge(at, following);
      previous = at;
      at = following;
    }
    std::sort(incident.begin(), incident.end());
    incident.erase(std::unique(incident.begin(), incident.end()), incident.end());
    curves.polylines.push_back(std::move(line));
    curves.incident_patches.push_back(std::move(incident));
  };
  for (const auto& [v, around] : next) {
    if (!corner(v)) continue;
    for (int w : around) {
      if (!used[Key(v, w)]) walk(v, w);
    }
  }
  for (const Edge& e : kept) {
    if (!used[e]) walk(e.first, e.second);
  }
  return curves;
}

std::vector<char> VerticesOnPolylines(const TetMesh& mesh, const std::vector<std::vector<Eigen::Vector3d>>& polylines,
                                      double tolerance_m) {
  std::vector<char> on(mesh.V.rows(), 0);
  for (int v = 0; v < mesh.V.rows(); ++v) {
    const Eigen::Vector3d p = mesh.V.row(v);
    for (const std::vector<Eigen::Vector3d>& line : polylines) {
      for (size_t i = 0; i + 1 < line.size() && !on[v]; ++i) {
        on[v] = SegmentDistance(p, line[i], line[i + 1]) <= tolerance_m;
      }
      if (on[v]) break;
    }
  }
  return on;
}

double FeatureDistance(const std::vector<std::vector<Eigen::Vector3d>>& polylines, const TetMesh& mesh) {
  if (polylines.empty()) return 0.0;
  const Eigen::MatrixX3i faces = BoundaryFaces(mesh.T);
  std::vector<Edge> edges;
  for (int f = 0; f < faces.rows(); ++f) {
    for (int c = 0; c < 3; ++c) edges.push_back(Key(faces(f, c), faces(f, (c + 1) % 3)));
  }
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  double largest = 0.0;
  auto farthest = [&](const Eigen::Vector3d& p) {
    double nearest = std::numeric_limits<double>::infinity();
    for (const Edge& e : edges) {
      nearest = std::min(nearest, SegmentDistance(p, mesh.V.row(e.first), mesh.V.row(e.second)));
    }
    largest = std::max(largest, nearest);
  };
  for (const std::vector<Eigen::Vector3d>& line : polylines) {
    for (size_t i = 0; i < line.size(); ++i) {
      farthest(line[i]);
      if (i + 1 < line.size()) farthest(0.5 * (line[i] + line[i + 1]));
    }
  }
  return largest;
}

}  // namespace softlab
