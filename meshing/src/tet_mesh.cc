#include "softlab/meshing/tet_mesh.h"

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <set>
#include <string>
#include <vector>

#include "softlab/core/error.h"

namespace softlab {

TetMesh MakeBoxTetMesh(double width_m, double thickness_m, double length_m, const BoxCells& cells) {
  if (!(width_m > 0 && thickness_m > 0 && length_m > 0)) {
    throw InputError("box mesh: sizes must be positive (got width " + std::to_string(width_m) +
                     " m, thickness " + std::to_string(thickness_m) + " m, length " +
                     std::to_string(length_m) + " m)");
  }
  if (cells.x < 1 || cells.y < 1 || cells.z < 1) {
    throw InputError("box mesh: cell counts must be at least 1 (got " + std::to_string(cells.x) +
                     " x " + std::to_string(cells.y) + " x " + std::to_string(cells.z) + ")");
  }
  const int nx = cells.x + 1, ny = cells.y + 1, nz = cells.z + 1;
  auto index = [&](int i, int j, int k) { return i + nx * (j + ny * k); };

  TetMesh mesh;
  mesh.V.resize(nx * ny * nz, 3);
  for (int k = 0; k < nz; ++k) {
    for (int j = 0; j < ny; ++j) {
      for (int i = 0; i < nx; ++i) {
        mesh.V.row(index(i, j, k)) << -0.5 * width_m + width_m * i / cells.x,
            -0.5 * thickness_m + thickness_m * j / cells.y, -length_m * k / cells.z;
      }
    }
  }

  // Kuhn split: each of the 3! axis orders gives a path 0 -> e_a -> e_a + e_b -> 7
  // through the cell's corners (corner bit 0 = +x, bit 1 = +y, bit 2 = +z).
  static const int kOrders[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2},
                                    {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  mesh.T.resize(6 * cells.x * cells.y * cells.z, 4);
  int t = 0;
  for (int k = 0; k < cells.z; ++k) {
    for (int j = 0; j < cells.y; ++j) {
      for (int i = 0; i < cells.x; ++i) {
        auto corner = [&](int bits) {
          return index(i + (bits & 1), j + ((bits >> 1) & 1), k + ((bits >> 2) & 1));
        };
        for (const auto& order : kOrders) {
          const int b1 = 1 << order[0];
          const int b2 = b1 | (1 << order[1]);
          mesh.T.row(t) << corner(0), corner(b1), corner(b2), corner(7);
          if (TetVolume(mesh, t) < 0) std::swap(mesh.T(t, 2), mesh.T(t, 3));
          ++t;
        }
      }
    }
  }
  return mesh;
}

double TetVolume(const TetMesh& mesh, int t) {
  const Eigen::Vector3d a = mesh.V.row(mesh.T(t, 0));
  Eigen::Matrix3d edges;
  for (int c = 0; c < 3; ++c) edges.col(c) = mesh.V.row(mesh.T(t, c + 1)).transpose() - a;
  return edges.determinant() / 6.0;
}

std::vector<double> LumpedNodeMasses(const TetMesh& mesh, double density_kg_m3) {
  std::vector<double> mass(mesh.V.rows(), 0.0);
  for (int t = 0; t < mesh.T.rows(); ++t) {
    const double quarter = 0.25 * density_kg_m3 * TetVolume(mesh, t);
    for (int c = 0; c < 4; ++c) mass[mesh.T(t, c)] += quarter;
  }
  return mass;
}

std::vector<std::pair<int, int>> TetEdges(const Eigen::MatrixX4i& T) {
  std::vector<std::pair<int, int>> edges;
  edges.reserve(6 * T.rows());
  for (int t = 0; t < T.rows(); ++t) {
    for (int a = 0; a < 4; ++a) {
      for (int b = a + 1; b < 4; ++b) {
        edges.emplace_back(std::min(T(t, a), T(t, b)), std::max(T(t, a), T(t, b)));
      }
    }
  }
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  return edges;
}

Eigen::MatrixX3i BoundaryFaces(const Eigen::MatrixX4i& T) {
  // The faces of a positive tet (a, b, c, d), each outward.
  static const int kFaces[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};
  struct Face {
    std::array<int, 3> sorted;
    std::array<int, 3> oriented;
  };
  std::vector<Face> faces;
  faces.reserve(4 * T.rows());
  for (int t = 0; t < T.rows(); ++t) {
    for (const auto& f : kFaces) {
      Face face{{T(t, f[0]), T(t, f[1]), T(t, f[2])}, {T(t, f[0]), T(t, f[1]), T(t, f[2])}};
      std::sort(face.sorted.begin(), face.sorted.end());
      faces.push_back(face);
    }
  }
  std::sort(faces.begin(), faces.end(),
            [](const Face& a, const Face& b) { return a.sorted < b.sorted; });
  std::vector<std::array<int, 3>> boundary;
  for (size_t i = 0; i < faces.size();) {
    size_t j = i + 1;
    while (j < faces.size() && faces[j].sorted == faces[i].sorted) ++j;
    if (j == i + 1) boundary.push_back(faces[i].oriented);
    i = j;
  }
  Eigen::MatrixX3i F(boundary.size(), 3);
  for (size_t f = 0; f < boundary.size(); ++f) {
    F.row(f) << boundary[f][0], boundary[f][1], boundary[f][2];
  }
  return F;
}

Eigen::Vector3d ClosestPointOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                       const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + d1 / (d1 - d3) * ab;
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + d2 / (d2 - d6) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) return b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b);
  const double denominator = 1.0 / (va + vb + vc);
  return a + ab * (vb * denominator) + ac * (vc * denominator);
}

namespace {

// Smallest dihedral angle of tet t (degrees).
double MinDihedral(const TetMesh& mesh, int t) {
  Eigen::Vector3d p[4];
  for (int c = 0; c < 4; ++c) p[c] = mesh.V.row(mesh.T(t, c));
  static const int kEdges[6][4] = {{0, 1, 2, 3}, {0, 2, 1, 3}, {0, 3, 1, 2},
                                   {1, 2, 0, 3}, {1, 3, 0, 2}, {2, 3, 0, 1}};
  double smallest = 180.0;
  for (const auto& e : kEdges) {
    const Eigen::Vector3d axis = (p[e[1]] - p[e[0]]).normalized();
    Eigen::Vector3d u = p[e[2]] - p[e[0]], v = p[e[3]] - p[e[0]];
    u -= u.dot(axis) * axis;
    v -= v.dot(axis) * axis;
    const double cosine = std::max(-1.0, std::min(1.0, u.dot(v) / (u.norm() * v.norm())));
    smallest = std::min(smallest, std::acos(cosine) * 180.0 / M_PI);
  }
  return smallest;
}

std::array<int, 3> SortedFace(int a, int b, int c) {
  std::array<int, 3> face = {a, b, c};
  std::sort(face.begin(), face.end());
  return face;
}

}  // namespace

int ImproveSlivers(TetMesh* mesh, double target_deg, int passes, const SliverSurface* along) {
  const int n = static_cast<int>(mesh->V.rows());
  std::vector<char> on_boundary(n, 0);
  const Eigen::MatrixX3i boundary = BoundaryFaces(mesh->T);
  std::vector<std::vector<int>> faces_around(n);
  for (int f = 0; f < boundary.rows(); ++f) {
    for (int c = 0; c < 3; ++c) {
      on_boundary[boundary(f, c)] = 1;
      faces_around[boundary(f, c)].push_back(f);
    }
  }
  auto face_normal = [&](int f) {
    const Eigen::Vector3d a = mesh->V.row(boundary(f, 0)), b = mesh->V.row(boundary(f, 1)),
                          c = mesh->V.row(boundary(f, 2));
    return (b - a).cross(c - a).eval();
  };
  std::vector<Eigen::Vector3d> original_normal(boundary.rows());
  for (int f = 0; f < boundary.rows(); ++f) original_normal[f] = face_normal(f);
  auto movable = [&](int v) {
    if (!on_boundary[v]) return true;
    return along != nullptr && along->V != nullptr && !(v < static_cast<int>(along->pinned.size()) && along->pinned[v]);
  };
  std::vector<std::vector<int>> around(n);
  for (int t = 0; t < mesh->T.rows(); ++t) {
    for (int c = 0; c < 4; ++c) around[mesh->T(t, c)].push_back(t);
  }
  // The smallest dihedral angle of the tets around v, or -1 if one inverts
  // or a boundary face around it turns by more than 60 degrees.
  auto worst_around = [&](int v) {
    double smallest = 180.0;
    for (int t : around[v]) {
      if (!(TetVolume(*mesh, t) > 0)) return -1.0;
      smallest = std::min(smallest, MinDihedral(*mesh, t));
    }
    for (int f : faces_around[v]) {
      const Eigen::Vector3d normal = face_normal(f);
      if (!(normal.dot(original_normal[f]) > 0.5 * normal.norm() * original_normal[f].norm())) return -1.0;
    }
    return smallest;
  };
  // A boundary vertex's moves land on the surface's nearest point among the
  // triangles near where it started.
  auto on_surface_face = [&](int f, const Eigen::Vector3d& p) {
    return ClosestPointOnTriangle(p, along->V->row((*along->F)(f, 0)), along->V->row((*along->F)(f, 1)),
                                  along->V->row((*along->F)(f, 2)));
  };
  std::vector<int> nearby;
  auto project = [&](const Eigen::Vector3d& p) {
    Eigen::Vector3d best = p;
    double best_distance = std::numeric_limits<double>::infinity();
    for (int f : nearby) {
      const Eigen::Vector3d q = on_surface_face(f, p);
      const double d = (q - p).squaredNorm();
      if (d < best_distance) {
        best_distance = d;
        best = q;
      }
    }
    return best;
  };
  int moves = 0;
  for (int pass = 0; pass < passes; ++pass) {
    std::vector<std::pair<double, int>> bad;
    for (int t = 0; t < mesh->T.rows(); ++t) {
      const double angle = MinDihedral(*mesh, t);
      if (angle < target_deg) bad.emplace_back(angle, t);
    }
    std::sort(bad.begin(), bad.end());
    const int before = moves;
    for (const auto& [angle, t] : bad) {
      for (int c = 0; c < 4; ++c) {
        const int v = mesh->T(t, c);
        if (!movable(v)) continue;
        const Eigen::Vector3d start = mesh->V.row(v);
        double shortest = std::numeric_limits<double>::infinity();
        for (int s : around[v]) {
          for (int k = 0; k < 4; ++k) {
            if (mesh->T(s, k) == v) continue;
            shortest = std::min(shortest, (mesh->V.row(mesh->T(s, k)).transpose() - start).norm());
          }
        }
        const bool surface = on_boundary[v];
        if (surface) {
          nearby.clear();
          for (int f = 0; f < along->F->rows(); ++f) {
            if ((on_surface_face(f, start) - start).norm() < 3 * shortest) nearby.push_back(f);
          }
          if (nearby.empty()) continue;
        }
        double best = worst_around(v);
        Eigen::Vector3d best_position = start;
        for (double step : {0.2, 0.1, 0.05, 0.02}) {
          for (bool improved = true; improved;) {
            improved = false;
            const Eigen::Vector3d from = best_position;
            for (int axis = 0; axis < 6; ++axis) {
              Eigen::Vector3d position = from;
              position[axis / 2] += (axis % 2 ? 1 : -1) * step * shortest;
              if (surface) position = project(position);
              mesh->V.row(v) = position;
              const double value = worst_around(v);
              if (value > best + 1e-9) {
                best = value;
                best_position = position;
                improved = true;
              }
            }
          }
        }
        mesh->V.row(v) = best_position;
        moves += best_position != start;
      }
    }
    if (moves == before) break;
  }
  return moves;
}

int PeelBoundarySlivers(TetMesh* mesh, double min_dihedral_deg) {
  static const int kFaces[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};
  int removed = 0;
  for (bool changed = true; changed;) {
    changed = false;
    const Eigen::MatrixX3i boundary = BoundaryFaces(mesh->T);
    std::set<std::array<int, 3>> boundary_faces;
    std::set<std::pair<int, int>> boundary_edges;
    for (int f = 0; f < boundary.rows(); ++f) {
      boundary_faces.insert(SortedFace(boundary(f, 0), boundary(f, 1), boundary(f, 2)));
      for (int k = 0; k < 3; ++k) {
        const int a = boundary(f, k), b = boundary(f, (k + 1) % 3);
        boundary_edges.insert({std::min(a, b), std::max(a, b)});
      }
    }
    std::vector<int> uses(mesh->V.rows(), 0);
    for (int t = 0; t < mesh->T.rows(); ++t)
      for (int c = 0; c < 4; ++c) ++uses[mesh->T(t, c)];

    std::vector<char> remove(mesh->T.rows(), 0);
    std::set<int> touched;  // vertices of tets removed in this pass: one change per region
    for (int t = 0; t < mesh->T.rows(); ++t) {
      if (MinDihedral(*mesh, t) >= min_dihedral_deg) continue;
      int on_boundary[4], count = 0;
      for (int f = 0; f < 4; ++f) {
        on_boundary[f] = boundary_faces.count(SortedFace(mesh->T(t, kFaces[f][0]), mesh->T(t, kFaces[f][1]),
                                                         mesh->T(t, kFaces[f][2])));
        count += on_boundary[f];
      }
      bool keeps_manifold = false;
      if (count == 2) {
        // The faces not on the boundary share the edge that becomes a boundary edge;
        // face f is opposite corner f, so that edge joins the two boundary faces' corners.
        int ends[2], n = 0;
        for (int f = 0; f < 4; ++f) {
          if (on_boundary[f]) ends[n++] = mesh->T(t, f);
        }
        keeps_manifold = boundary_edges.count({std::min(ends[0], ends[1]), std::max(ends[0], ends[1])}) == 0;
      } else if (count == 3) {
        for (int f = 0; f < 4; ++f) {
          if (!on_boundary[f]) keeps_manifold = uses[mesh->T(t, f)] == 1;  // the apex
        }
      }
      bool isolated = true;
      for (int c = 0; c < 4; ++c) isolated = isolated && touched.count(mesh->T(t, c)) == 0;
      if (!keeps_manifold || !isolated) continue;
      remove[t] = 1;
      for (int c = 0; c < 4; ++c) touched.insert(mesh->T(t, c));
      ++removed;
      changed = true;
    }
    if (!changed) break;
    Eigen::MatrixX4i kept(mesh->T.rows() - std::count(remove.begin(), remove.end(), 1), 4);
    for (int t = 0, k = 0; t < mesh->T.rows(); ++t) {
      if (!remove[t]) kept.row(k++) = mesh->T.row(t);
    }
    mesh->T = kept;
  }
  return removed;
}

int CompactTetMesh(TetMesh* mesh, int* flipped) {
  int flips = 0;
  for (int t = 0; t < mesh->T.rows(); ++t) {
    if (TetVolume(*mesh, t) < 0) {
      std::swap(mesh->T(t, 2), mesh->T(t, 3));
      ++flips;
    }
  }
  if (flipped != nullptr) *flipped = flips;
  std::vector<int> new_index(mesh->V.rows(), -1);
  int used = 0;
  for (int t = 0; t < mesh->T.rows(); ++t) {
    for (int c = 0; c < 4; ++c) {
      int& index = new_index[mesh->T(t, c)];
      if (index < 0) index = used++;
    }
  }
  // Keep the original vertex order among the used ones.
  used = 0;
  for (int& index : new_index) {
    if (index >= 0) index = used++;
  }
  Eigen::MatrixX3d V(used, 3);
  for (int v = 0; v < static_cast<int>(new_index.size()); ++v) {
    if (new_index[v] >= 0) V.row(new_index[v]) = mesh->V.row(v);
  }
  for (int t = 0; t < mesh->T.rows(); ++t) {
    for (int c = 0; c < 4; ++c) mesh->T(t, c) = new_index[mesh->T(t, c)];
  }
  const int removed = static_cast<int>(mesh->V.rows()) - used;
  mesh->V = V;
  return removed;
}

TetMesh MirrorTetMesh(const TetMesh& half, int axis, double value_m, double tolerance_m) {
  const int n = static_cast<int>(half.V.rows());
  TetMesh out;
  std::vector<int> image(n);  // each vertex's mirror image
  std::vector<Eigen::RowVector3d> added;
  out.V = half.V;
  for (int v = 0; v < n; ++v) {
    const double offset = half.V(v, axis) - value_m;
    if (offset > tolerance_m) {
      throw InputError("mesh: vertex " + std::to_string(v) + " lies " + std::to_string(offset * 1e3) +
                       " mm beyond the mirror plane");
    }
    if (offset >= -tolerance_m) {
      out.V(v, axis) = value_m;
      image[v] = v;
    } else {
      Eigen::RowVector3d p = half.V.row(v);
      p[axis] = 2 * value_m - p[axis];
      image[v] = n + static_cast<int>(added.size());
      added.push_back(p);
    }
  }
  out.V.conservativeResize(n + static_cast<int>(added.size()), 3);
  for (size_t k = 0; k < added.size(); ++k) out.V.row(n + static_cast<int>(k)) = added[k];
  const int t = static_cast<int>(half.T.rows());
  out.T.resize(2 * t, 4);
  out.T.topRows(t) = half.T;
  // A reflection reverses orientation: swap two corners.
  for (int e = 0; e < t; ++e) out.T.row(t + e) << image[half.T(e, 1)], image[half.T(e, 0)], image[half.T(e, 2)],
                                  image[half.T(e, 3)];
  return out;
}

}  // namespace softlab
