// softlab mesh: a CAD surface (OBJ, OFF, STL, PLY) to a checked tet mesh.

#include <iostream>

#include "commands.h"
#include "softlab/core/error.h"
#include "softlab/core/io.h"
#include "softlab/core/units.h"
#include "softlab/meshing/quality.h"
#include "softlab/meshing/repair.h"
#include "softlab/meshing/size_field.h"
#include "softlab/meshing/surface_check.h"
#include "softlab/meshing/tet_io.h"
#include "softlab/meshing/tet_mesher.h"

namespace softlab {
namespace {

// Checks the surface and, if asked, repairs it; throws with every defect named.
SurfaceMesh PrepareSurface(const std::string& path, SurfaceMesh surface, bool repair,
                           const RepairOptions& repair_options) {
  SurfaceDefects defects = CheckSurface(surface);
  if (defects.ok()) {
    if (defects.unused_vertices > 0) {
      std::cout << "note: " << defects.unused_vertices << " unused vertices ignored\n";
    }
    return surface;
  }
  if (!repair) {
    const bool wrap_needed = defects.boundary_edges > 0 || defects.self_intersections > 0 ||
                             defects.nonmanifold_edges > 0;
    throw InputError(path + ": cannot mesh: " + defects.Describe() + " (try --repair" +
                     (wrap_needed ? " wrap" : "") + ")");
  }
  std::vector<std::string> changes;
  surface = RepairSurface(surface, repair_options, &changes);
  for (const std::string& change : changes) std::cout << "repair: " << change << "\n";
  defects = CheckSurface(surface);
  if (!defects.ok()) {
    throw InputError(path + ": cannot mesh after repair: " + defects.Describe() +
                     (repair_options.mode == RepairMode::kSoup ? " (try --repair wrap)" : ""));
  }
  return surface;
}

}  // namespace

CommandRunner AddMeshCommand(CLI::App* app) {
  CLI::App* command = app->add_subcommand(
      "mesh", "CAD surface (OBJ, OFF, STL, PLY) to a tetrahedral mesh with CGAL, checked first");
  struct Args {
    std::string input, output;
    std::string size{"0"}, facet_distance{"0"};
    std::string units{"m"}, out_units{"m"};
    std::string input_format{"auto"}, format{"auto"};
    std::string repair;
    std::string wrap_alpha{"0"}, wrap_offset{"0"};
    std::string report;
    std::string min_feature_length{"0"};
    std::vector<std::string> refine, mirror;
    MeshingOptions meshing;
    bool no_features{false}, perturb{false}, no_exude{false}, no_embed{false}, no_peel{false}, no_improve{false};
  };
  auto args = std::make_shared<Args>();
  command->add_option("input", args->input, "surface: .obj, .off, .stl (ASCII or binary), .ply")->required();
  command->add_option("-o,--output", args->output,
                      "tet mesh: .node (+ .ele, .face), .tet, .mesh, .vtk or .msh")
      ->required();
  command->add_option("--size", args->size, "target element size (m, cm, mm); 0 = min(bounding diagonal / 20, volume / (2 area))")
      ->capture_default_str();
  command->add_option("--refine", args->refine,
                      "finer near a region, repeatable: box:X0,Y0,Z0,X1,Y1,Z1:SIZE[:GRADING] or "
                      "plane:AXIS=VALUE:SIZE[:GRADING] (coordinates in --units; the size grows by GRADING, "
                      "default 0.5, per unit distance from the region, up to --size)");
  command->add_option("--mirror", args->mirror,
                      "a symmetry plane of the surface, AXIS=VALUE in --units, repeatable: the part below every "
                      "plane is meshed and reflected, so the mesh is as symmetric as the body");
  command->add_option("--max-tets", args->meshing.max_tets,
                      "refuse, before meshing, a size field expected to need more tets than this")
      ->capture_default_str();
  command->add_option("--units", args->units, "what the input's numbers mean: m, cm, mm, um")
      ->capture_default_str();
  command->add_option("--out-units", args->out_units, "units of the written coordinates: m, cm, mm, um")
      ->capture_default_str();
  command->add_option("--input-format", args->input_format, "obj, off, stl, ply or auto (by extension)")
      ->capture_default_str();
  command->add_option("--format", args->format, "tetgen, tet, mesh, vtk, msh or auto (by extension)")
      ->capture_default_str();
  command->add_option("--repair", args->repair,
                      "repair before meshing: soup (default when given without a value: duplicates, "
                      "degenerate faces, orientation, stitching) or wrap (alpha wrap: holes, "
                      "self-intersections)")
      ->expected(0, 1);
  command->add_option("--wrap-alpha", args->wrap_alpha,
                      "wrap: largest gap the wrap does not enter (m, cm, mm); 0 = diagonal / 20")
      ->capture_default_str();
  command->add_option("--wrap-offset", args->wrap_offset,
                      "wrap: distance of the wrap from the input (m, cm, mm); 0 = alpha / 30")
      ->capture_default_str();
  command->add_option("--facet-distance", args->facet_distance,
                      "surface approximation bound (m, cm, mm); 0 = size / 20")
      ->capture_default_str();
  command->add_option("--feature-angle", args->meshing.feature_angle_deg,
                      "edges sharper than this are protected (degrees)")
      ->capture_default_str();
  command->add_flag("--no-features", args->no_features, "do not protect sharp edges");
  command->add_option("--min-feature-length", args->min_feature_length,
                      "creases shorter than this in all are not protected (m, cm, mm); "
                      "0 = max(size, bounding diagonal / 10)")
      ->capture_default_str();
  command->add_option("--facet-angle", args->meshing.facet_angle_deg,
                      "lower bound on surface triangle angles (degrees)")
      ->capture_default_str();
  command->add_option("--radius-edge", args->meshing.radius_edge_ratio,
                      "upper bound on cell circumradius / shortest edge (dimensionless)")
      ->capture_default_str();
  command->add_flag("--odt", args->meshing.odt, "ODT smoothing");
  command->add_flag("--lloyd", args->meshing.lloyd, "Lloyd smoothing");
  command->add_flag("--perturb", args->perturb,
                    "CGAL's sliver perturbation before the vertex moves (slower, and not better on any input tried)");
  command->add_flag("--no-exude", args->no_exude, "skip sliver exudation");
  command->add_option("--sliver-bound", args->meshing.sliver_bound_deg,
                      "the vertex moves aim for dihedral angles above this or 15, perturbation (--perturb) "
                      "above this, exudation above this or 20 (degrees)")
      ->capture_default_str();
  command->add_flag("--no-peel", args->no_peel, "keep boundary slivers (below --sliver-bound or 15 degrees)");
  command->add_flag("--no-improve", args->no_improve,
                    "do not move the vertices of tets under 15 degrees (or --sliver-bound) afterwards");
  command->add_option("--seed", args->meshing.seed, "random seed (same seed, same mesh)")->capture_default_str();
  command->add_flag("--no-embed", args->no_embed,
                    ".tet output: leave out the l lines embedding the input's vertices");
  command->add_option("--report", args->report, "quality report JSON (softlab.mesh-quality/1)");

  CLI::App* command_ref = command;
  return [args, command_ref]() {
    // Parse everything, and check the outputs, before any work.
    const double in_unit = UnitToSi(args->units, Dimension::kLength, "--units");
    const double out_unit = UnitToSi(args->out_units, Dimension::kLength, "--out-units");
    MeshingOptions meshing = args->meshing;
    meshing.size_m = ParseQuantity(args->size, Dimension::kLength, "--size");
    meshing.facet_distance_m = ParseQuantity(args->facet_distance, Dimension::kLength, "--facet-distance");
    meshing.protect_features = !args->no_features;
    meshing.min_feature_length_m = ParseQuantity(args->min_feature_length, Dimension::kLength, "--min-feature-length");
    meshing.perturb = args->perturb;
    meshing.exude = !args->no_exude;
    meshing.peel = !args->no_peel;
    meshing.improve = !args->no_improve;
    for (const std::string& spec : args->refine) meshing.refine.push_back(ParseSizeRegion(spec, in_unit, "--refine"));
    for (const std::string& spec : args->mirror) meshing.mirror.push_back(ParseAxisPlane(spec, in_unit, "--mirror"));
    std::string error;
    if (!meshing.IsValid(&error)) throw InputError("mesh: " + error);
    RepairOptions repair;
    const bool repair_asked = command_ref->count("--repair") > 0;
    repair.mode = ParseRepairMode(args->repair);
    repair.wrap_alpha_m = ParseQuantity(args->wrap_alpha, Dimension::kLength, "--wrap-alpha");
    repair.wrap_offset_m = ParseQuantity(args->wrap_offset, Dimension::kLength, "--wrap-offset");
    const SurfaceFormat input_format = ParseSurfaceFormat(args->input_format);
    TetFormat format = ParseTetFormat(args->format);
    if (format == TetFormat::kAuto) format = TetFormatOfPath(args->output);
    CheckWritable(args->output);
    if (!args->report.empty()) CheckWritable(args->report);

    const SurfaceMesh input = ReadSurface(args->input, input_format, in_unit);
    const SurfaceMesh surface = PrepareSurface(args->input, input, repair_asked, repair);
    MeshingSummary summary;
    const TetMesh mesh = MeshSurface(surface, meshing, &summary);
    for (const SizeRegion& region : meshing.refine) std::cout << "refine: " << region.Describe() << "\n";
    for (const AxisPlane& plane : meshing.mirror) {
      std::cout << "mirror: the part below " << "xyz"[plane.axis] << " = " << FormatNumber(plane.value_m * 1e3)
                << " mm meshed and reflected\n";
    }
    TetQuality quality = MeasureQuality(mesh, EnclosedVolume(surface));
    quality.seconds = summary.seconds;

    TetWriteOptions write;
    write.metres_per_unit = out_unit;
    if (format == TetFormat::kTet && !args->no_embed) write.render = &input;
    WriteTetMesh(mesh, args->output, format, write);
    if (!args->report.empty()) WriteFileAtomic(args->report, quality.Json());
    std::cout << args->output << ": size " << FormatNumber(summary.size_m) << " m, " << summary.feature_edges
              << " feature edges protected (" << summary.feature_creases - summary.dropped_creases << " of "
              << summary.feature_creases << " creases; the rest shorter than "
              << FormatNumber(summary.min_feature_length_m)
              << " m), features within " << FormatNumber(summary.feature_distance_m) << " m (every crease within "
              << FormatNumber(summary.crease_distance_m) << " m), "
              << summary.peeled_slivers << " boundary slivers peeled, " << summary.improving_moves
              << " vertex moves for slivers\n"
              << quality.Table();
    if (quality.slivers_below_10deg > 0) {
      std::cerr << "softlab: warning: " << quality.slivers_below_10deg << " of " << quality.tets
                << " tets have a dihedral angle under 10 degrees (the smallest "
                << FormatNumber(quality.min_dihedral_deg) << "); they stiffen an FEM body and slow its solver "
                << "(try --sliver-bound, --size or --min-feature-length)\n";
    }
    return 0;
  };
}

}  // namespace softlab
