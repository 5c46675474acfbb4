// softlab mesh against TetGen and Gmsh (Debian's tetgen and gmsh packages) on
// the same clean inputs at matched tet counts (within 20%): wall time of each
// command (read, mesh, write), minimum dihedral angle, maximum radius-edge
// ratio, the share of tets under 10 and under 15 degrees and volume error, all
// measured by the same code (softlab's quality).
// Run: build/bench/mesh_compare   (needs: apt-get install tetgen gmsh)

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "common/shared_data.h"
#include "common/temp_folder.h"
#include "meshing/procedural.h"
#include "softlab/meshing/quality.h"
#include "softlab/meshing/tet_io.h"

namespace {

using softlab::SurfaceMesh;
using softlab::TetMesh;
using softlab::TetQuality;

struct Result {
  double seconds{NAN};
  TetQuality quality;
  bool ok{false};
};

double Run(const std::string& command) {
  const auto start = std::chrono::steady_clock::now();
  const int status = std::system((command + " > /dev/null 2>&1").c_str());
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return status == 0 ? seconds : NAN;
}

void WriteOff(const SurfaceMesh& s, const std::string& path) {
  std::ofstream out(path);
  out.precision(17);
  out << "OFF\n" << s.V.rows() << " " << s.F.rows() << " 0\n";
  for (int v = 0; v < s.V.rows(); ++v) out << s.V(v, 0) << " " << s.V(v, 1) << " " << s.V(v, 2) << "\n";
  for (int f = 0; f < s.F.rows(); ++f) out << "3 " << s.F(f, 0) << " " << s.F(f, 1) << " " << s.F(f, 2) << "\n";
}

void WriteStl(const SurfaceMesh& s, const std::string& path) {
  std::ofstream out(path);
  out.precision(17);
  out << "solid s\n";
  for (int f = 0; f < s.F.rows(); ++f) {
    out << "facet normal 0 0 0\nouter loop\n";
    for (int c = 0; c < 3; ++c) out << "vertex " << s.V(s.F(f, c), 0) << " " << s.V(s.F(f, c), 1) << " " << s.V(s.F(f, c), 2) << "\n";
    out << "endloop\nendfacet\n";
  }
  out << "endsolid s\n";
}

Result Measure(double seconds, const std::string& mesh_path, double surface_volume) {
  Result r;
  r.seconds = seconds;
  if (std::isnan(seconds)) return r;
  try {
    const TetMesh mesh = softlab::ReadTetMesh(mesh_path);
    r.quality = softlab::MeasureQuality(mesh, surface_volume);
    r.ok = true;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "  %s: %s\n", mesh_path.c_str(), e.what());
  }
  return r;
}

// Adjusts a size parameter until the tet count is within 20% of `target`.
template <typename MeshWith>
Result Match(int target, double parameter, double exponent, MeshWith mesh_with) {
  Result r;
  for (int attempt = 0; attempt < 8; ++attempt) {
    r = mesh_with(parameter);
    if (!r.ok || r.quality.tets == 0) return r;
    const double ratio = static_cast<double>(r.quality.tets) / target;
    if (std::abs(ratio - 1.0) <= 0.2) return r;
    parameter *= std::pow(ratio, exponent);
  }
  return r;
}

// One table row; `target` > 0 marks counts more than 20% away as unmatched.
void Print(const char* input, const char* tool, const Result& r, int target = 0) {
  if (!r.ok) {
    std::printf("%-14s %-8s %8s\n", input, tool, "failed");
    return;
  }
  const bool matched = target <= 0 || std::abs(static_cast<double>(r.quality.tets) / target - 1.0) <= 0.2;
  const double tets = std::max(1, r.quality.tets);
  std::printf("%-14s %-8s %8d %9.2f %10.2f %8.3f%% %8.3f%% %10.2f %+9.2f%%%s\n", input, tool, r.quality.tets,
              r.seconds, r.quality.min_dihedral_deg, 100.0 * r.quality.slivers_below_10deg / tets,
              100.0 * r.quality.tets_below_15deg / tets, r.quality.max_radius_edge_ratio,
              r.quality.volume_error_percent, matched ? "" : "  (count not matched)");
}

}  // namespace

int main() {
  if (std::system("command -v tetgen > /dev/null && command -v gmsh > /dev/null") != 0) {
    std::fprintf(stderr, "mesh_compare needs TetGen and Gmsh: apt-get install tetgen gmsh\n");
    return 1;
  }
  const std::string dir = softlab::testing::MakeTempFolder("mesh_compare");
  struct Input {
    std::string name;
    SurfaceMesh surface;
  };
  std::vector<Input> inputs = {{"box", softlab::testing::Box(0.05, 0.02, 0.01)},
                               {"cylinder", softlab::testing::Cylinder(0.01, 0.04, 48)},
                               {"torus", softlab::testing::Torus(0.03, 0.01, 48, 24)}};
  const std::string shared = softlab::testing::SharedDataDir("meshes");
  if (!shared.empty()) {
    for (const char* name : {"cube", "sphere", "elephant", "fandisk", "bunny"}) {
      inputs.push_back({name, softlab::ReadSurface(shared + "/" + name + ".off")});
    }
    inputs.push_back({"finger", softlab::ReadSurface(shared + "/finger.stl", softlab::SurfaceFormat::kAuto, 1e-3)});
  }

  std::printf("%-14s %-8s %8s %9s %10s %9s %9s %10s %10s\n", "input", "tool", "tets", "wall (s)", "min dih.",
              "< 10 deg", "< 15 deg", "max r/e", "volume");
  for (const Input& input : inputs) {
    const std::string stem = dir + "/" + input.name;
    WriteOff(input.surface, stem + ".off");
    WriteStl(input.surface, stem + ".stl");
    const double volume = softlab::EnclosedVolume(input.surface);

    // softlab, default settings: the tet count the others are matched to.
    const Result ours = Measure(Run(std::string(SOFTLAB_BIN) + " mesh " + stem + ".off -o " + stem + "_softlab.vtk"),
                                stem + "_softlab.vtk", volume);
    Print(input.name.c_str(), "softlab", ours);
    if (!ours.ok) continue;
    const int target = ours.quality.tets;

    // TetGen: quality bound 1.414 (its default), maximum volume a.
    const Result tetgen = Match(target, 3.0 * volume / target, 1.0, [&](double a) {
      char flags[64];
      std::snprintf(flags, sizeof(flags), "-pq1.414a%.6g -Q", a);
      return Measure(Run("tetgen " + std::string(flags) + " " + stem + ".off"), stem + ".1.node", volume);
    });
    Print(input.name.c_str(), "tetgen", tetgen, target);

    // Gmsh: the STL as one discrete surface, Delaunay 3D, maximum size h.
    const double h0 = std::cbrt(6.0 * volume / target) * 1.5;
    const Result gmsh = Match(target, h0, 1.0 / 3.0, [&](double h) {
      std::ofstream geo(stem + ".geo");
      // Gmsh's recipe for STL input: classify and remesh the surface, then fill it.
      geo << "Merge \"" << stem << ".stl\";\nClassifySurfaces{40 * Pi / 180, 1, 1, Pi};\nCreateGeometry;\n"
          << "Surface Loop(1) = Surface{:};\nVolume(1) = {1};\n"
          << "Mesh.MeshSizeMax = " << h << ";\nMesh.MeshSizeMin = " << h / 4 << ";\n";
      geo.close();
      return Measure(Run("gmsh -3 " + stem + ".geo -format msh22 -o " + stem + "_gmsh.msh"), stem + "_gmsh.msh",
                     volume);
    });
    Print(input.name.c_str(), "gmsh", gmsh, target);
  }
  std::system(("rm -rf " + dir).c_str());
  return 0;
}
