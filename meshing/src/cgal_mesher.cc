// CGAL 3D mesh generation (Mesh_3) of a polyhedral domain with features. The
// heaviest translation unit of the project: keep CGAL's meshing here only.

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Mesh_complex_3_in_triangulation_3.h>
#include <CGAL/Mesh_criteria_3.h>
#include <CGAL/Mesh_triangulation_3.h>
#include <CGAL/Polyhedral_mesh_domain_with_features_3.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Random.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/make_mesh_3.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <sstream>
#include <vector>

#include "softlab/core/error.h"
#include "softlab/meshing/features.h"
#include "softlab/meshing/quality.h"
#include "softlab/meshing/repair.h"
#include "softlab/meshing/surface_check.h"
#include "softlab/meshing/tet_mesher.h"

namespace softlab {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;
using Polyhedron = CGAL::Surface_mesh<Point>;
using Domain = CGAL::Polyhedral_mesh_domain_with_features_3<Kernel, Polyhedron>;
using Triangulation = CGAL::Mesh_triangulation_3<Domain, CGAL::Default, CGAL::Sequential_tag>::type;
using Complex = CGAL::Mesh_complex_3_in_triangulation_3<Triangulation, Domain::Corner_index, Domain::Curve_index>;
using Criteria = CGAL::Mesh_criteria_3<Triangulation>;

// Default facet distance = size / this: keeps the volume of curved inputs
// within 1% at the default size.
constexpr double kDefaultDistanceDivisor = 20.0;
// Exudation (cheap: it changes weights, not positions) aims at least this
// high, and boundary slivers under this are peeled, whatever the sliver
// bound: with CGAL's perturbation at 12 degrees the tets under 15 degrees
// fell from 0.7-1.9% to 0.05-0.8% on the box, sphere, torus, fandisk and
// bunny at the same time.
constexpr double kExudeBoundDeg = 20.0;
constexpr double kPeelBoundDeg = 15.0;
// Then the vertices of the tets still under this are moved (ImproveSlivers):
// every clean input ends above 15 degrees, in a fifth of the time CGAL's
// perturbation took to reach 12 on the scans.
constexpr double kImproveBoundDeg = 15.0;
constexpr int kImprovePasses = 5;

// A size for CGAL's criteria: min(base, scale x SizeAt(regions)), or the
// base alone when scale is 0 or there are no regions.
struct SizeField {
  double base_m;
  const std::vector<SizeRegion>* regions;
  double scale;
  template <typename BarePoint, typename Index>
  double operator()(const BarePoint& p, int, const Index&) const {
    if (scale == 0 || regions->empty()) return base_m;
    const Eigen::Vector3d x(CGAL::to_double(p.x()), CGAL::to_double(p.y()), CGAL::to_double(p.z()));
    return std::min(base_m, scale * SizeAt(std::numeric_limits<double>::infinity(), *regions, x));
  }
};

}  // namespace

double DefaultMeshSize(const SurfaceMesh& surface) {
  const double diagonal = (surface.V.colwise().maxCoeff() - surface.V.colwise().minCoeff()).norm();
  double area = 0.0;
  for (int f = 0; f < surface.F.rows(); ++f) {
    const Eigen::Vector3d a = surface.V.row(surface.F(f, 0)), b = surface.V.row(surface.F(f, 1)),
                          c = surface.V.row(surface.F(f, 2));
    area += 0.5 * (b - a).cross(c - a).norm();
  }
  const double thickness = area > 0 ? std::abs(EnclosedVolume(surface)) / area : diagonal;
  return std::min(diagonal / 20.0, 0.5 * thickness);
}

double DefaultMinFeatureLength(const SurfaceMesh& surface, double size_m) {
  const double diagonal = (surface.V.colwise().maxCoeff() - surface.V.colwise().minCoeff()).norm();
  return std::max(size_m, diagonal / 10.0);
}

bool MeshingOptions::IsValid(std::string* error) const {
  std::ostringstream why;
  if (!(size_m >= 0) || !std::isfinite(size_m)) {
    why << "size must be positive (got " << size_m << " m)";
  } else if (!(min_feature_length_m >= 0) || !std::isfinite(min_feature_length_m)) {
    why << "the minimum feature length must be zero or positive (got " << min_feature_length_m << " m)";
  } else if (!(facet_distance_m >= 0) || !std::isfinite(facet_distance_m)) {
    why << "facet distance must be positive (got " << facet_distance_m << " m)";
  } else if (!(feature_angle_deg > 0 && feature_angle_deg < 180)) {
    why << "feature angle must be in (0, 180) degrees (got " << feature_angle_deg << ")";
  } else if (!(facet_angle_deg > 0 && facet_angle_deg <= 30)) {
    why << "facet angle must be in (0, 30] degrees (got " << facet_angle_deg << ")";
  } else if (!(radius_edge_ratio >= 1)) {
    why << "radius-edge ratio must be at least 1 (got " << radius_edge_ratio << ")";
  } else if (odt && lloyd) {
    why << "choose ODT or Lloyd smoothing, not both";
  } else if (mirror.size() > 3) {
    why << "at most three mirror planes (got " << mirror.size() << ")";
  } else if (!(max_tets > 0)) {
    why << "the tet limit must be positive (got " << max_tets << ")";
  }
  for (const SizeRegion& region : refine) {
    std::string bad;
    if (why.str().empty() && !region.IsValid(&bad)) why << "refinement " << region.Describe() << ": " << bad;
  }
  if (error != nullptr) *error = why.str();
  return why.str().empty();
}

namespace {

// The part below every mirror plane meshed, then reflected in each plane,
// the last first; refused unless the result has the surface's volume and
// extent within 1%.
TetMesh MeshMirrored(const SurfaceMesh& surface, const MeshingOptions& options, MeshingSummary* summary) {
  SurfaceMesh part = surface;
  for (const AxisPlane& plane : options.mirror) part = ClipSurfaceBelow(part, plane.axis, plane.value_m);
  MeshingOptions each = options;
  each.mirror.clear();
  each.max_tets = options.max_tets / std::pow(2.0, static_cast<double>(options.mirror.size()));
  if (each.size_m == 0) each.size_m = DefaultMeshSize(surface);
  TetMesh mesh = MeshSurface(part, each, summary);
  for (auto plane = options.mirror.rbegin(); plane != options.mirror.rend(); ++plane) {
    mesh = MirrorTetMesh(mesh, plane->axis, plane->value_m, 1e-6 * each.size_m);
  }
  const double volume = MeasureQuality(mesh, 0.0).mesh_volume_m3, expected = std::abs(EnclosedVolume(surface));
  const Eigen::RowVector3d diagonal = surface.V.colwise().maxCoeff() - surface.V.colwise().minCoeff();
  const double extent = ((mesh.V.colwise().minCoeff() - surface.V.colwise().minCoeff()).cwiseAbs() +
                         (mesh.V.colwise().maxCoeff() - surface.V.colwise().maxCoeff()).cwiseAbs())
                            .maxCoeff();
  if (std::abs(volume - expected) > 0.01 * expected || extent > 0.01 * diagonal.norm()) {
    std::ostringstream why;
    why << "mesh: the surface is not symmetric about the mirror planes: the mirrored mesh's volume is "
        << volume * 1e6 << " cm^3 against the surface's " << expected * 1e6 << " cm^3, its extent off by "
        << extent * 1e3 << " mm";
    throw InputError(why.str());
  }
  return mesh;
}

}  // namespace

TetMesh MeshSurface(const SurfaceMesh& surface, const MeshingOptions& options, MeshingSummary* summary) {
  std::string error;
  if (!options.IsValid(&error)) throw InputError("mesh: " + error);
  if (!options.mirror.empty()) return MeshMirrored(surface, options, summary);
  // CGAL crashes on open or non-manifold input: never hand it one.
  const SurfaceDefects defects = CheckSurface(surface, /*count_self_intersections=*/false);
  if (!defects.ok()) throw InputError("mesh: cannot mesh: " + defects.Describe());
  const auto start = std::chrono::steady_clock::now();
  MeshingSummary local;
  MeshingSummary& s = summary != nullptr ? *summary : local;

  // Surface to a CGAL polyhedron.
  std::vector<Point> points;
  std::vector<std::vector<std::size_t>> faces;
  for (int v = 0; v < surface.V.rows(); ++v) points.emplace_back(surface.V(v, 0), surface.V(v, 1), surface.V(v, 2));
  for (int f = 0; f < surface.F.rows(); ++f) {
    faces.push_back({std::size_t(surface.F(f, 0)), std::size_t(surface.F(f, 1)), std::size_t(surface.F(f, 2))});
  }
  Polyhedron polyhedron;
  CGAL::Polygon_mesh_processing::polygon_soup_to_polygon_mesh(points, faces, polyhedron);
  if (polyhedron.number_of_faces() != static_cast<size_t>(surface.F.rows()) ||
      polyhedron.number_of_vertices() != static_cast<size_t>(surface.V.rows())) {
    throw InputError("mesh: the surface did not convert face for face (is it manifold?)");
  }

  s.size_m = options.size_m > 0 ? options.size_m : DefaultMeshSize(surface);
  s.facet_distance_m = options.facet_distance_m > 0 ? options.facet_distance_m : s.size_m / kDefaultDistanceDivisor;
  s.estimated_tets = EstimateTetCount(surface, s.size_m, options.refine);
  if (s.estimated_tets > options.max_tets) {
    std::ostringstream why;
    why << "mesh: the size field needs about " << std::llround(s.estimated_tets) << " tets, above the limit of "
        << std::llround(options.max_tets) << " (raise --max-tets, or coarsen --size or --refine)";
    throw InputError(why.str());
  }

  // The features to protect, and the surface's patches between them (each
  // face's, from 1) set before the domain copies the surface, as CGAL's own
  // detection would set them, with each curve's incident patches.
  FeatureCurves curves;
  std::vector<Domain::Polyline_with_context> polylines;
  if (options.protect_features) {
    s.min_feature_length_m = options.min_feature_length_m > 0 ? options.min_feature_length_m
                                                              : DefaultMinFeatureLength(surface, s.size_m);
    curves = SharpFeatureCurves(surface, options.feature_angle_deg, s.min_feature_length_m);
    s.feature_creases = curves.creases;
    s.dropped_creases = curves.dropped_creases;
    auto patch = polyhedron.add_property_map<Polyhedron::Face_index, int>("f:patch_id", 1).first;
    for (int f = 0; f < surface.F.rows(); ++f) patch[Polyhedron::Face_index(f)] = curves.face_patch[f];
    for (size_t k = 0; k < curves.polylines.size(); ++k) {
      Domain::Polyline_with_context curve;
      curve.context.id = static_cast<int>(k + 1);
      curve.context.adjacent_patches_ids.insert(curves.incident_patches[k].begin(), curves.incident_patches[k].end());
      for (const Eigen::Vector3d& p : curves.polylines[k]) curve.polyline_content.emplace_back(p.x(), p.y(), p.z());
      polylines.push_back(std::move(curve));
    }
  }

  // Deterministic: CGAL's perturbation draws from its (thread-local) default generator.
  CGAL::Random random(options.seed);
  CGAL::get_default_random() = CGAL::Random(options.seed);
  Domain domain(polyhedron, &random);
  if (!polylines.empty()) domain.add_features_with_context(polylines.begin(), polylines.end());

  // The size field: the base size, finer near the --refine regions; the
  // facet distance follows the local size unless it was given. Without
  // regions CGAL gets the plain numbers.
  const SizeField size{s.size_m, &options.refine, 1.0};
  const SizeField distance{s.facet_distance_m, &options.refine,
                           options.facet_distance_m > 0 ? 0.0 : 1.0 / kDefaultDistanceDivisor};
  const auto mesh_with = [&](const auto& size_arg, const auto& distance_arg) {
    using namespace CGAL::parameters;
    const Criteria criteria(edge_size = size_arg, facet_angle = options.facet_angle_deg, facet_size = size_arg,
                            facet_distance = distance_arg, cell_radius_edge_ratio = options.radius_edge_ratio,
                            cell_size = size_arg);
    return CGAL::make_mesh_3<Complex>(
        domain, criteria, features(domain),
        options.lloyd ? CGAL::parameters::lloyd() : CGAL::parameters::no_lloyd(),
        options.odt ? CGAL::parameters::odt() : CGAL::parameters::no_odt(),
        // No time limit (0): left unset, CGAL stops perturbation and exudation
        // after as long as the refinement took, so a busy machine got another mesh.
        options.perturb ? CGAL::parameters::perturb(time_limit = 0, sliver_bound = options.sliver_bound_deg)
                        : CGAL::parameters::no_perturb(),
        options.exude
            ? CGAL::parameters::exude(time_limit = 0, sliver_bound = std::max(options.sliver_bound_deg, kExudeBoundDeg))
            : CGAL::parameters::no_exude());
  };
  const Complex complex = options.refine.empty() ? mesh_with(s.size_m, s.facet_distance_m) : mesh_with(size, distance);

  s.feature_edges = static_cast<int>(complex.number_of_edges_in_complex());

  // Cells of the complex to arrays.
  std::map<Triangulation::Vertex_handle, int> index;
  std::vector<std::array<int, 4>> tets;
  std::vector<Point> positions;
  for (auto cell = complex.cells_in_complex_begin(); cell != complex.cells_in_complex_end(); ++cell) {
    std::array<int, 4> tet;
    for (int c = 0; c < 4; ++c) {
      const auto vertex = cell->vertex(c);
      const auto [it, inserted] = index.emplace(vertex, static_cast<int>(positions.size()));
      if (inserted) positions.push_back(vertex->point().point());
      tet[c] = it->second;
    }
    tets.push_back(tet);
  }
  if (tets.empty()) throw InputError("mesh: CGAL produced no tetrahedra (is the surface closed and outward?)");
  TetMesh mesh;
  mesh.V.resize(positions.size(), 3);
  for (size_t v = 0; v < positions.size(); ++v) mesh.V.row(v) << positions[v].x(), positions[v].y(), positions[v].z();
  mesh.T.resize(tets.size(), 4);
  for (size_t t = 0; t < tets.size(); ++t) mesh.T.row(t) << tets[t][0], tets[t][1], tets[t][2], tets[t][3];
  int flipped = 0;
  CompactTetMesh(&mesh, &flipped);  // orientation first: the peeling reads outward faces
  if (options.peel) s.peeled_slivers = PeelBoundarySlivers(&mesh, std::max(options.sliver_bound_deg, kPeelBoundDeg));
  s.removed_vertices = CompactTetMesh(&mesh, &s.flipped_tets);
  s.flipped_tets = flipped;
  if (options.improve) {
    // Boundary vertices move on the input surface; those on protected features stay.
    SliverSurface along{&surface.V, &surface.F, VerticesOnPolylines(mesh, curves.polylines, 1e-7 * s.size_m)};
    s.improving_moves =
        ImproveSlivers(&mesh, std::max(options.sliver_bound_deg, kImproveBoundDeg), kImprovePasses, &along);
  }
  s.feature_distance_m = FeatureDistance(curves.polylines, mesh);
  s.crease_distance_m = options.protect_features && s.dropped_creases == 0 ? s.feature_distance_m
                                               : FeatureDistance(SharpFeatureCurves(surface, options.feature_angle_deg,
                                                                                    0.0).polylines, mesh);
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return mesh;
}

}  // namespace softlab
