#include "softlab/meshing/embedding.h"

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <sstream>
#include <unordered_map>

namespace softlab {
namespace {

using Tet = std::array<Eigen::Vector3d, 4>;

double Volume(const Tet& t) { return std::abs((t[1] - t[0]).cross(t[2] - t[0]).dot(t[3] - t[0])) / 6.0; }

// The triangular prism with ends (a0, a1, a2) and (b0, b1, b2), a_i joined
// to b_i by edges, as three tets. Exact when its side faces are planar, as
// they are for the pieces a plane cuts from a tet.
void AddPrism(const Eigen::Vector3d& a0, const Eigen::Vector3d& a1, const Eigen::Vector3d& a2,
              const Eigen::Vector3d& b0, const Eigen::Vector3d& b1, const Eigen::Vector3d& b2, std::vector<Tet>* out) {
  out->push_back({a0, a1, a2, b0});
  out->push_back({a1, a2, b0, b1});
  out->push_back({a2, b0, b1, b2});
}

// Keeps the part of each tet where sign x[axis] <= sign bound, as tets.
std::vector<Tet> Clip(const std::vector<Tet>& tets, int axis, double sign, double bound) {
  std::vector<Tet> out;
  for (const Tet& t : tets) {
    std::array<double, 4> s;
    std::vector<int> in, away;
    for (int i = 0; i < 4; ++i) {
      s[i] = sign * (t[i][axis] - bound);
      (s[i] <= 0 ? in : away).push_back(i);
    }
    // The point where the edge i-j meets the plane.
    const auto cut = [&](int i, int j) -> Eigen::Vector3d {
      if (s[i] == 0) return t[i];  // exactly, so a piece that only touches the plane has no volume
      if (s[j] == 0) return t[j];
      const double f = s[i] / (s[i] - s[j]);
      Eigen::Vector3d p = t[i] + f * (t[j] - t[i]);
      p[axis] = bound;
      return p;
    };
    if (away.empty()) {
      out.push_back(t);
    } else if (in.size() == 1) {
      const int i = in[0];
      out.push_back({t[i], cut(i, away[0]), cut(i, away[1]), cut(i, away[2])});
    } else if (in.size() == 3) {
      const int l = away[0];
      AddPrism(t[in[0]], t[in[1]], t[in[2]], cut(l, in[0]), cut(l, in[1]), cut(l, in[2]), &out);
    } else if (in.size() == 2) {
      const int i = in[0], j = in[1], k = away[0], l = away[1];
      AddPrism(t[i], cut(i, k), cut(i, l), t[j], cut(j, k), cut(j, l), &out);
    }
  }
  return out;
}

// The embedding of the positive sums, normalised (rounding can leave a node
// that only touches the region a weight of -1e-17).
Embedding FromWeights(const std::map<int, double>& sums, const TetMesh& mesh) {
  Embedding e;
  double total = 0.0;
  for (const auto& [node, w] : sums) {
    if (!(w > 0)) continue;
    e.nodes.push_back(node);
    e.weights.push_back(w);
    total += w;
  }
  for (double& w : e.weights) w /= total;
  e.rest_m = e.At(mesh.V);
  return e;
}

}  // namespace

Eigen::Vector3d Embedding::At(const Eigen::MatrixX3d& x) const {
  return Evaluate([&](int n) -> Eigen::Vector3d { return x.row(n).transpose(); });
}

Eigen::Vector4d Barycentric(const TetMesh& mesh, int t, const Eigen::Vector3d& p) {
  const Eigen::Vector3d x0 = mesh.V.row(mesh.T(t, 0)).transpose();
  Eigen::Matrix3d d;
  for (int c = 0; c < 3; ++c) d.col(c) = mesh.V.row(mesh.T(t, c + 1)).transpose() - x0;
  const Eigen::Vector3d b = d.partialPivLu().solve(p - x0);
  return {1.0 - b.sum(), b[0], b[1], b[2]};
}

TetLocator::TetLocator(const TetMesh& mesh) : mesh_(&mesh) {
  // A uniform grid of the tets' bounding boxes, about one tet per cell.
  low_ = mesh.V.colwise().minCoeff();
  const Eigen::RowVector3d high = mesh.V.colwise().maxCoeff();
  const double volume = std::max((high - low_).prod(), 1e-30);
  cell_ = std::cbrt(volume / std::max<long>(1, mesh.T.rows())) * 2.0;
  dims_ = ((high - low_) / cell_).array().ceil().cast<int>().max(1).transpose();
  for (int t = 0; t < mesh.T.rows(); ++t) {
    Eigen::Vector3d tlow = mesh.V.row(mesh.T(t, 0)), thigh = tlow;
    for (int c = 1; c < 4; ++c) {
      tlow = tlow.cwiseMin(mesh.V.row(mesh.T(t, c)).transpose());
      thigh = thigh.cwiseMax(mesh.V.row(mesh.T(t, c)).transpose());
    }
    const Eigen::Array3i a = CellOf(tlow), b = CellOf(thigh);
    for (int z = a(2); z <= b(2); ++z)
      for (int y = a(1); y <= b(1); ++y)
        for (int x = a(0); x <= b(0); ++x) grid_[Key({x, y, z})].push_back(t);
  }
}

Eigen::Array3i TetLocator::CellOf(const Eigen::Vector3d& p) const {
  // Clamped before the cast, so a point far outside stays in range.
  const Eigen::Array3d f = ((p.transpose() - low_) / cell_).array().floor().transpose();
  return f.max(0.0).min((dims_ - 1).cast<double>()).cast<int>();
}

long TetLocator::Key(const Eigen::Array3i& c) const {
  return (static_cast<long>(c(2)) * dims_(1) + c(1)) * dims_(0) + c(0);
}

int TetLocator::Locate(const Eigen::Vector3d& point, Eigen::Vector4d* weights) const {
  const Eigen::Array3i center = CellOf(point);
  int best = -1;
  double best_score = -std::numeric_limits<double>::infinity();
  Eigen::Vector4d best_weights = Eigen::Vector4d::Zero();
  // Search rings of cells outward until a containing tet or some candidates are found.
  const int max_ring = dims_.maxCoeff();
  for (int ring = 0; ring <= max_ring && (best < 0 || best_score < 0) && (ring <= 1 || best < 0); ++ring) {
    for (int z = center(2) - ring; z <= center(2) + ring; ++z)
      for (int y = center(1) - ring; y <= center(1) + ring; ++y)
        for (int x = center(0) - ring; x <= center(0) + ring; ++x) {
          if (std::max({std::abs(x - center(0)), std::abs(y - center(1)), std::abs(z - center(2))}) != ring) continue;
          if (x < 0 || y < 0 || z < 0 || x >= dims_(0) || y >= dims_(1) || z >= dims_(2)) continue;
          const auto found = grid_.find(Key({x, y, z}));
          if (found == grid_.end()) continue;
          for (int t : found->second) {
            const Eigen::Vector4d w = Barycentric(*mesh_, t, point);
            if (w.minCoeff() > best_score) {
              best_score = w.minCoeff();
              best = t;
              best_weights = w;
            }
          }
        }
  }
  *weights = best_weights;
  return best;
}

TetCoordinates LocateInTets(const TetMesh& mesh, const Eigen::MatrixX3d& points) {
  const TetLocator locator(mesh);
  TetCoordinates embedding;
  embedding.tet.resize(points.rows());
  embedding.weights.resize(points.rows(), 4);
  for (int p = 0; p < points.rows(); ++p) {
    Eigen::Vector4d w;
    embedding.tet(p) = locator.Locate(points.row(p).transpose(), &w);
    embedding.weights.row(p) = w.transpose();
  }
  return embedding;
}

Embedding EmbedPoint(const TetMesh& mesh, const Eigen::Vector3d& p, const TetLocator* locator) {
  Eigen::Vector4d b;
  int t = locator != nullptr ? locator->Locate(p, &b) : TetLocator(mesh).Locate(p, &b);
  if (t < 0) return Embedding();
  double outside = 0.0;
  if (b.minCoeff() < 0) {
    // Outside every tet: the nearest point of the body, on the nearest tet.
    outside = std::numeric_limits<double>::infinity();
    for (int u = 0; u < mesh.T.rows(); ++u) {
      for (int f = 0; f < 4; ++f) {
        const Eigen::Vector3d q = ClosestPointOnTriangle(p, mesh.V.row(mesh.T(u, (f + 1) % 4)).transpose(),
                                                         mesh.V.row(mesh.T(u, (f + 2) % 4)).transpose(),
                                                         mesh.V.row(mesh.T(u, (f + 3) % 4)).transpose());
        if ((q - p).norm() < outside) {
          outside = (q - p).norm();
          t = u;
          b = Barycentric(mesh, u, q).cwiseMax(0.0);
        }
      }
    }
    b /= b.sum();
  }
  std::map<int, double> sums;
  for (int c = 0; c < 4; ++c) sums[mesh.T(t, c)] += b[c];
  Embedding e = FromWeights(sums, mesh);
  e.outside_m = outside;
  return e;
}

Embedding EmbedBoxMean(const TetMesh& mesh, const Eigen::Vector3d& low, const Eigen::Vector3d& high) {
  std::map<int, double> sums;  // int_{box and body} N_n dV
  double total = 0.0;
  for (int t = 0; t < mesh.T.rows(); ++t) {
    Tet tet;
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
    for (int c = 0; c < 4; ++c) {
      tet[c] = mesh.V.row(mesh.T(t, c)).transpose();
      lo = lo.cwiseMin(tet[c]);
      hi = hi.cwiseMax(tet[c]);
    }
    if ((hi.array() < low.array()).any() || (lo.array() > high.array()).any()) continue;
    std::vector<Tet> pieces{tet};
    for (int axis = 0; axis < 3 && !pieces.empty(); ++axis) {
      if (lo[axis] < low[axis]) pieces = Clip(pieces, axis, -1.0, low[axis]);
      if (hi[axis] > high[axis]) pieces = Clip(pieces, axis, 1.0, high[axis]);
    }
    // N_n is linear: its integral over a piece is the piece's volume times
    // N_n at the piece's centroid.
    for (const Tet& piece : pieces) {
      const double v = Volume(piece);
      if (!(v > 0)) continue;
      const Eigen::Vector4d b = Barycentric(mesh, t, (piece[0] + piece[1] + piece[2] + piece[3]) / 4.0);
      for (int c = 0; c < 4; ++c) sums[mesh.T(t, c)] += v * b[c];
      total += v;
    }
  }
  if (!(total > 0)) return Embedding();
  Embedding e = FromWeights(sums, mesh);
  e.volume_m3 = total;
  return e;
}

std::string DescribeExtentMm(const TetMesh& mesh) {
  std::ostringstream out;
  // + 0.0 prints -0 as 0.
  const Eigen::RowVector3d lo = mesh.V.colwise().minCoeff() * 1e3 + Eigen::RowVector3d::Zero(),
                           hi = mesh.V.colwise().maxCoeff() * 1e3 + Eigen::RowVector3d::Zero();
  out << "[" << lo[0] << ", " << hi[0] << "] x [" << lo[1] << ", " << hi[1] << "] x [" << lo[2] << ", " << hi[2]
      << "] mm";
  return out.str();
}

}  // namespace softlab
