#pragma once
// The fully soft robot of the paper's Section 3.2: a tetrahedral body of one
// silicone, moved by shape-memory-alloy muscle wires anchored in it. A
// SoftRobotModel is immutable data read from a "softlab.soft_robot/1" JSON
// file (schema in docs/robots.md) that names a tet mesh (from `softlab mesh`)
// and, as boxes, the mesh regions each muscle is anchored in. The bundled
// caterpillar is built by MakeCaterpillar. SI units; z up, forward +x, the
// ground is the plane z = 0.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "softlab/core/json.h"
#include "softlab/meshing/embedding.h"
#include "softlab/meshing/surface_io.h"
#include "softlab/meshing/tet_mesh.h"
#include "softlab/sim/robot.h"

namespace softlab {

/// A marker or wire point farther outside the mesh than this fraction of its
/// mean tet edge is refused; closer (a point on a curved surface the mesh's
/// facets cut), it is embedded at the nearest point of the body.
constexpr double kEmbedTolerance = 0.1;

/// The silicone, and the position-based model's calibrated stand-in for it.
struct SoftMaterial {
  RobotMaterial bulk;              // name, density, E, nu, damping time
  // simulators.pbd of material.json: link stiffness, velocity damping, solver
  // iterations and the step they were calibrated at.
  bool has_pbd{false};
  double pbd_stiffness{0.0};       // kLST in (0, 1]
  double pbd_damping{0.0};         // kDP in [0, 1]
  int pbd_iterations{0};
  double pbd_dt_s{0.0};
};

/// A shape-memory-alloy wire (after Flexinol-type NiTi wire) between two
/// anchors embedded in the body (embedding.h): each end is the body's mean
/// over a box, or a point. Its heat h in [0, 1] follows the command with
/// first-order lags: dh/dt = (1 - h) / heating_s while on, -h / cooling_s
/// while off (integrated exactly per step). Heated, its rest length shortens
/// to L0 (1 - strain h). How it acts depends on the body (docs/robots.md):
///   softlab-fem, reduced and Bullet's fem: a pull of max_force_n h along the
///        line between the two embedded ends while the wire is longer than
///        its rest length, spread by the ends' shape-function weights (a
///        uniform body force over a box); it never pushes.
///   pbd: Bullet's links join nodes, so the wire is links from every node
///        carrying weight in one anchor to every such node of the other,
///        solved with the body's links at the material's pbd stiffness, rest
///        lengths set each step; links are two-sided, so a wire pushed
///        shorter than its rest length pushes back, and a position-based
///        body has no forces, so no force limit applies. These nodes are
///        the mesh's, so the pbd wire alone depends on the tets.
struct SmaParameters {
  double strain{0.04};         // recoverable contraction (fraction of L0)
  // fem: pull of the fully heated wire (N). The bundled neck (6 x 8 mm, 10 mm,
  // 169 kPa) takes about 0.8 N/mm, so a gap's 4% (0.57 mm) needs about
  // 0.12 N per wire; at 1 N the four wires of one gap crush the neck and
  // invert elements within 0.5 s (measured).
  double max_force_n{0.3};
  double heating_s{0.1};       // heating time constant (s)
  double cooling_s{0.4};       // cooling time constant (s)
  // A taut wire is a spring whose pull rises from 0 to its limit over this
  // fraction of the recoverable contraction (strain x L0) past its heated
  // rest length: the pull is continuous in the length, so a wire that has
  // shortened to its rest length holds there instead of switching on and
  // off from step to step.
  double ramp{0.05};

  bool IsValid(std::string* error) const;
};

struct SoftMuscle {
  std::string name;
  std::string group;          // muscles of one group span the same gap and feed each other's controller
  Embedding a, b;             // the wire's ends, embedded in the mesh
  double rest_length_m{0.0};  // |b - a| at rest: the robot file's geometry on any mesh
};

struct SoftMarker {
  std::string name;
  Embedding at;  // the marker's point, barycentric in the tet holding it
};

struct SoftRobotModel {
  std::string name;
  std::string source_path;
  std::string source_sha256;          // of the robot file
  std::string mesh_path;              // as resolved
  std::string mesh_sha256;
  TetMesh mesh;                       // at rest, resting on z = 0
  Eigen::MatrixX3i surface;           // #F by 3 boundary triangles (for drawing)
  std::vector<double> node_mass_kg;   // #V lumped: rho V / 4 per tet
  SoftMaterial material;
  SmaParameters sma;
  double friction{0.8};               // Coulomb coefficient with the ground
  std::vector<SoftMuscle> muscles;
  std::vector<std::vector<int>> groups;  // muscle indices per group, in file order
  std::vector<SoftMarker> markers;
  Embedding leading_edge;             // the body's mean over the leading-edge box: its x is the robot's front
  Json controller;                    // the "controller" block, read by evolve/

  double total_mass_kg() const;
  int num_nodes() const { return static_cast<int>(mesh.V.rows()); }
};

/// Reads a soft-robot file and its mesh (path relative to the file). Throws
/// InputError "path: /pointer: what" on a malformed file, a mesh that cannot
/// be read, an anchor or leading-edge box that holds no part of the body, a
/// wire end or a marker outside the body (more than kEmbedTolerance of the
/// mean tet edge), or a wire whose two ends coincide.
SoftRobotModel ReadSoftRobotFile(const std::string& path);

/// ReadSoftRobotFile on text already in memory; `origin` names it in errors,
/// and the mesh is found relative to its folder.
SoftRobotModel ParseSoftRobotJson(const std::string& text, const std::string& origin);

/// True if the JSON file at `path` declares "softlab.soft_robot/1".
bool IsSoftRobotFile(const std::string& path);

/// The model with another material (lumped masses follow its density).
SoftRobotModel WithSoftMaterial(const SoftRobotModel& model, const SoftMaterial& material);

/// The model with its values scaled (robot.h): the ground friction, every
/// wire's pull (force), heating and cooling times, and the bulk material's
/// Young's modulus (stiffness) and damping time. The position-based block is
/// left as it is (its stiffness has no units to scale). InputError unless
/// every scale is positive and finite, and the rise-time scale (which only a
/// lumped robot's actuators have) is 1.
SoftRobotModel ScaledSoftRobot(const SoftRobotModel& model, const RobotScales& scales);

/// The parametric caterpillar: `segments` boxes in a row along +x, joined by
/// narrower necks across the gaps, resting on z = 0 with its tail at x = 0.
struct CaterpillarShape {
  int segments{5};
  double segment_length_m{0.020};
  double gap_m{0.010};
  double height_m{0.016};
  double width_m{0.020};
  double neck_height_m{0.006};   // neck cross-section, centred on the segments'
  double neck_width_m{0.008};
  double anchor_depth_m{0.004};  // muscle anchor boxes: this deep into each segment face,
  double anchor_size_m{0.005};   // ... this tall and wide, in the face's corners

  bool IsValid(std::string* error) const;
};

/// The closed, outward surface of the caterpillar (a union of boxes,
/// triangulated on one grid), in metres.
SurfaceMesh MakeCaterpillarSurface(const CaterpillarShape& shape);

/// The robot file for the caterpillar's mesh at `mesh_file`: four muscles per
/// gap (top-left, top-right, bottom-left, bottom-right, group "gap<k>"), a
/// marker on top of each segment and one at the leading edge, the default
/// material, wire and controller.
Json CaterpillarRobotJson(const CaterpillarShape& shape, const std::string& mesh_file);

}  // namespace softlab
