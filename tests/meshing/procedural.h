#pragma once
// Surfaces the meshing tests make themselves: closed box, cylinder and torus,
// and the broken ones (a box with a face missing, two intersecting boxes, a box
// facing inward), plus an OBJ writer so the CLI can be fed the same shapes.

#include <cmath>
#include <fstream>
#include <string>
#include <vector>

#include "softlab/meshing/surface_io.h"

namespace softlab::testing {

inline SurfaceMesh FromLists(const std::vector<std::array<double, 3>>& v, const std::vector<std::array<int, 3>>& f) {
  SurfaceMesh s;
  s.V.resize(v.size(), 3);
  s.F.resize(f.size(), 3);
  for (size_t i = 0; i < v.size(); ++i) s.V.row(i) << v[i][0], v[i][1], v[i][2];
  for (size_t i = 0; i < f.size(); ++i) s.F.row(i) << f[i][0], f[i][1], f[i][2];
  return s;
}

/// Axis-aligned box [x0, x0 + a] x [0, b] x [0, c], outward; `skip_face` (0-5) leaves one side open.
inline SurfaceMesh Box(double a, double b, double c, double x0 = 0.0, int skip_face = -1) {
  std::vector<std::array<double, 3>> v;
  for (int k = 0; k < 8; ++k) v.push_back({x0 + a * (k & 1), b * ((k >> 1) & 1), c * ((k >> 2) & 1)});
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {1, 3, 7, 5}, {0, 4, 6, 2}};
  std::vector<std::array<int, 3>> f;
  for (int q = 0; q < 6; ++q) {
    if (q == skip_face) continue;
    f.push_back({quads[q][0], quads[q][1], quads[q][2]});
    f.push_back({quads[q][0], quads[q][2], quads[q][3]});
  }
  return FromLists(v, f);
}

/// Cylinder of radius r and height h about z, n sides, outward.
inline SurfaceMesh Cylinder(double r, double h, int n) {
  std::vector<std::array<double, 3>> v = {{0, 0, 0}, {0, 0, h}};
  for (int i = 0; i < n; ++i) {
    const double a = 2 * M_PI * i / n;
    v.push_back({r * std::cos(a), r * std::sin(a), 0});
    v.push_back({r * std::cos(a), r * std::sin(a), h});
  }
  std::vector<std::array<int, 3>> f;
  for (int i = 0; i < n; ++i) {
    const int b0 = 2 + 2 * i, t0 = b0 + 1, b1 = 2 + 2 * ((i + 1) % n), t1 = b1 + 1;
    f.push_back({0, b1, b0});
    f.push_back({1, t0, t1});
    f.push_back({b0, b1, t1});
    f.push_back({b0, t1, t0});
  }
  return FromLists(v, f);
}

/// Torus with radii R (tube centre) and r (tube), n x m quads, outward.
inline SurfaceMesh Torus(double big_r, double r, int n, int m) {
  std::vector<std::array<double, 3>> v;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < m; ++j) {
      const double u = 2 * M_PI * i / n, w = 2 * M_PI * j / m;
      v.push_back({(big_r + r * std::cos(w)) * std::cos(u), (big_r + r * std::cos(w)) * std::sin(u), r * std::sin(w)});
    }
  }
  std::vector<std::array<int, 3>> f;
  auto id = [&](int i, int j) { return (i % n) * m + (j % m); };
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < m; ++j) {
      f.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      f.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  }
  return FromLists(v, f);
}

/// Two unit boxes overlapping by half, as one surface (self-intersecting).
inline SurfaceMesh IntersectingBoxes() {
  const SurfaceMesh a = Box(1, 1, 1), b = Box(1, 1, 1, 0.5);
  SurfaceMesh s;
  s.V.resize(16, 3);
  s.V << a.V, b.V;
  s.F.resize(24, 3);
  s.F << a.F, (b.F.array() + 8).matrix();
  return s;
}

/// A unit box with every face reversed.
inline SurfaceMesh InwardBox() {
  SurfaceMesh s = Box(1, 1, 1);
  s.F.col(1).swap(s.F.col(2));
  return s;
}

/// Writes an OBJ (1-based faces) for CLI tests.
inline void WriteObj(const SurfaceMesh& s, const std::string& path) {
  std::ofstream out(path);
  out.precision(17);
  for (int v = 0; v < s.V.rows(); ++v) out << "v " << s.V(v, 0) << " " << s.V(v, 1) << " " << s.V(v, 2) << "\n";
  for (int f = 0; f < s.F.rows(); ++f) out << "f " << s.F(f, 0) + 1 << " " << s.F(f, 1) + 1 << " " << s.F(f, 2) + 1 << "\n";
}

}  // namespace softlab::testing
