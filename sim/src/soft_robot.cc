#include "softlab/sim/soft_robot.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include "softlab/core/error.h"
#include "softlab/core/io.h"
#include "softlab/core/sha256.h"
#include "softlab/core/units.h"
#include "softlab/meshing/tet_io.h"

namespace softlab {

bool SmaParameters::IsValid(std::string* error) const {
  std::ostringstream why;
  if (!(strain > 0 && strain < 0.2)) {
    why << "wire strain must be in (0, 0.2) (got " << strain << ")";
  } else if (!(max_force_n > 0) || !std::isfinite(max_force_n)) {
    why << "wire force limit must be positive (got " << max_force_n << " N)";
  } else if (!(heating_s >= 0 && cooling_s >= 0) || !std::isfinite(heating_s + cooling_s)) {
    why << "heating and cooling times must be zero or positive (got " << heating_s << ", " << cooling_s << " s)";
  } else if (!(ramp > 0 && ramp <= 1)) {
    why << "wire ramp must be in (0, 1] (got " << ramp << ")";
  }
  if (error != nullptr) *error = why.str();
  return why.str().empty();
}

double SoftRobotModel::total_mass_kg() const {
  double total = 0.0;
  for (double m : node_mass_kg) total += m;
  return total;
}

namespace {

std::string Mm(const Eigen::Vector3d& p) {
  std::ostringstream out;
  out << "(" << p.x() * 1e3 << ", " << p.y() * 1e3 << ", " << p.z() * 1e3 << ") mm";
  return out.str();
}

// The point field "point_m": [x, y, z], embedded in the tet holding it;
// `what` names it ("marker 'HEAD'") in the error if it is outside the body.
Embedding PointIn(const TetMesh& mesh, const TetLocator& locator, double mean_edge_m, const JsonField& field,
                  const std::string& what) {
  const std::vector<double> p = field.Numbers(3);
  const Eigen::Vector3d point(p[0], p[1], p[2]);
  Embedding e = EmbedPoint(mesh, point, &locator);
  if (e.empty() || e.outside_m > kEmbedTolerance * mean_edge_m) {
    std::ostringstream why;
    why << what << " at " << Mm(point) << " is " << e.outside_m * 1e3 << " mm outside the body (the mesh spans "
        << DescribeExtentMm(mesh) << ")";
    field.Fail(why.str());
  }
  return e;
}

// The body's mean over the box field {"min_m": [x, y, z], "max_m": [x, y, z]}.
Embedding BoxMeanIn(const TetMesh& mesh, const JsonField& box, const std::string& what) {
  const std::vector<double> low = box["min_m"].Numbers(3), high = box["max_m"].Numbers(3);
  for (int k = 0; k < 3; ++k) {
    if (!(low[k] <= high[k])) box.Fail("min_m must not exceed max_m on any axis");
  }
  const Eigen::Vector3d lo(low[0], low[1], low[2]), hi(high[0], high[1], high[2]);
  Embedding e = EmbedBoxMean(mesh, lo, hi);
  if (e.empty()) {
    box.Fail(what + ": the box " + Mm(lo) + " to " + Mm(hi) + " holds no part of the body (the mesh spans " +
             DescribeExtentMm(mesh) + ")");
  }
  return e;
}

// A wire end: a box ({"min_m", "max_m"}, the body's mean over it) or a point ({"point_m"}).
Embedding WireEnd(const TetMesh& mesh, const TetLocator& locator, double mean_edge_m, const JsonField& end,
                  const std::string& what) {
  if (end.Has("point_m")) return PointIn(mesh, locator, mean_edge_m, end["point_m"], what);
  return BoxMeanIn(mesh, end, what);
}

// The mean length of the tets' edges (each tet's six; shared edges count once per tet).
double MeanEdge(const TetMesh& mesh) {
  double sum = 0.0;
  for (int t = 0; t < mesh.T.rows(); ++t) {
    for (int a = 0; a < 4; ++a) {
      for (int b = a + 1; b < 4; ++b) sum += (mesh.V.row(mesh.T(t, a)) - mesh.V.row(mesh.T(t, b))).norm();
    }
  }
  return mesh.T.rows() == 0 ? 0.0 : sum / (6.0 * static_cast<double>(mesh.T.rows()));
}

SoftMaterial ParseSoftMaterial(const JsonField& field) {
  SoftMaterial m;
  m.bulk = ParseRobotMaterial(field, 0.005);
  if (field.Has("pbd")) {
    const JsonField pbd = field["pbd"];
    m.has_pbd = true;
    m.pbd_stiffness = pbd["stiffness"].PositiveNumber();
    if (m.pbd_stiffness > 1) pbd["stiffness"].Fail("must be in (0, 1]");
    m.pbd_damping = pbd["damping_coefficient"].NonNegativeNumber();
    if (m.pbd_damping > 1) pbd["damping_coefficient"].Fail("must be in [0, 1]");
    m.pbd_iterations = pbd["iterations"].Integer();
    if (m.pbd_iterations < 1) pbd["iterations"].Fail("must be at least 1");
    m.pbd_dt_s = pbd["dt_s"].PositiveNumber();
  }
  return m;
}

SmaParameters ParseSma(const JsonField& field) {
  SmaParameters p;
  p.strain = field.NumberOr("strain", p.strain);
  p.max_force_n = field.NumberOr("max_force_n", p.max_force_n);
  p.heating_s = field.NumberOr("heating_s", p.heating_s);
  p.cooling_s = field.NumberOr("cooling_s", p.cooling_s);
  p.ramp = field.NumberOr("ramp", p.ramp);
  std::string error;
  if (!p.IsValid(&error)) field.Fail(error);
  return p;
}

std::string Directory(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? "." : path.substr(0, slash);
}

}  // namespace

bool IsSoftRobotFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) return false;
  std::stringstream text;
  text << in.rdbuf();
  const Json json = Json::parse(text.str(), nullptr, /*allow_exceptions=*/false);
  return json.is_object() && json.contains("format") && json["format"] == "softlab.soft_robot/1";
}

SoftRobotModel ReadSoftRobotFile(const std::string& path) { return ParseSoftRobotJson(ReadFileBytes(path), path); }

SoftRobotModel ParseSoftRobotJson(const std::string& text, const std::string& path) {
  const Json json = ParseJsonText(text, path);
  const JsonField root(json, path);
  RequireFormat(root, "softlab.soft_robot/1", "soft-robot");

  SoftRobotModel model;
  model.name = root["name"].String();
  model.source_path = path;
  model.source_sha256 = Sha256Hex(text);

  // The mesh, in its own units, relative to the robot file.
  const std::string mesh_name = root["mesh"].String();
  model.mesh_path = !mesh_name.empty() && mesh_name[0] == '/' ? mesh_name : JoinPath(Directory(path), mesh_name);
  const double metres_per_unit =
      UnitToSi(root.StringOr("mesh_units", "m"), Dimension::kLength, path + ": /mesh_units");
  try {
    model.mesh = ReadTetMesh(model.mesh_path, TetFormat::kAuto, metres_per_unit);
  } catch (const InputError& e) {
    throw InputError(path + ": /mesh: " + e.what());
  }
  if (model.mesh.T.rows() == 0) root["mesh"].Fail("the mesh '" + model.mesh_path + "' has no tetrahedra");
  for (int t = 0; t < model.mesh.T.rows(); ++t) {
    if (!(TetVolume(model.mesh, t) > 0)) {
      root["mesh"].Fail("tetrahedron " + std::to_string(t) + " of '" + model.mesh_path + "' is inverted or flat");
    }
  }
  model.mesh_sha256 = Sha256OfFile(model.mesh_path);

  model.material = ParseSoftMaterial(root["material"]);
  model.node_mass_kg = LumpedNodeMasses(model.mesh, model.material.bulk.density_kg_m3);
  model.sma = root.Has("sma") ? ParseSma(root["sma"]) : SmaParameters();
  model.friction = root.Has("ground") ? root["ground"]["friction"].NonNegativeNumber() : model.friction;

  // Muscles and their groups; regions are in the mesh's coordinates (m).
  const double mean_edge = MeanEdge(model.mesh);
  const TetLocator locator(model.mesh);
  const JsonField muscles = root["muscles"];
  if (muscles.size() == 0) muscles.Fail("a soft robot needs at least one muscle");
  std::map<std::string, int> group_index;
  for (size_t i = 0; i < muscles.size(); ++i) {
    const JsonField entry = muscles.At(i);
    SoftMuscle muscle;
    muscle.name = entry["name"].String();
    for (const SoftMuscle& other : model.muscles) {
      if (other.name == muscle.name) entry["name"].Fail("muscle '" + muscle.name + "' is named twice");
    }
    muscle.group = entry.StringOr("group", muscle.name);
    muscle.a = WireEnd(model.mesh, locator, mean_edge, entry["a"], "end a of muscle '" + muscle.name + "'");
    muscle.b = WireEnd(model.mesh, locator, mean_edge, entry["b"], "end b of muscle '" + muscle.name + "'");
    muscle.rest_length_m = (muscle.b.rest_m - muscle.a.rest_m).norm();
    if (!(muscle.rest_length_m > 1e-4)) {
      entry.Fail("the ends of muscle '" + muscle.name + "' coincide (" + Mm(muscle.a.rest_m) + " and " +
                 Mm(muscle.b.rest_m) + ")");
    }
    auto [it, added] = group_index.emplace(muscle.group, static_cast<int>(model.groups.size()));
    if (added) model.groups.emplace_back();
    model.groups[it->second].push_back(static_cast<int>(model.muscles.size()));
    model.muscles.push_back(muscle);
  }

  if (root.Has("markers")) {
    const JsonField markers = root["markers"];
    for (size_t i = 0; i < markers.size(); ++i) {
      const JsonField entry = markers.At(i);
      SoftMarker marker;
      marker.name = entry["name"].String();
      marker.at = PointIn(model.mesh, locator, mean_edge, entry["point_m"], "marker '" + marker.name + "'");
      model.markers.push_back(marker);
    }
  }
  model.leading_edge = BoxMeanIn(model.mesh, root["leading_edge"], "the leading edge");
  model.controller = root.Has("controller") ? json["controller"] : Json::object();

  // Rest on the ground: the lowest node at z = 0 (the embeddings' weights
  // hold; their rest points move with the mesh).
  model.mesh.V.col(2).array() -= model.mesh.V.col(2).minCoeff();
  for (SoftMuscle& muscle : model.muscles) {
    for (Embedding* end : {&muscle.a, &muscle.b}) end->rest_m = end->At(model.mesh.V);
  }
  for (SoftMarker& marker : model.markers) marker.at.rest_m = marker.at.At(model.mesh.V);
  model.leading_edge.rest_m = model.leading_edge.At(model.mesh.V);
  model.surface = BoundaryFaces(model.mesh.T);
  return model;
}

SoftRobotModel WithSoftMaterial(const SoftRobotModel& model, const SoftMaterial& material) {
  SoftRobotModel out = model;
  out.material = material;
  out.node_mass_kg = LumpedNodeMasses(out.mesh, material.bulk.density_kg_m3);
  return out;
}

SoftRobotModel ScaledSoftRobot(const SoftRobotModel& model, const RobotScales& scales) {
  CheckRobotScales(model.name, scales);
  if (scales.rise_time != 1) {
    throw InputError("robot '" + model.name + "' has SMA wires, not actuators with a rise time: scale its heating "
                     "and cooling times");
  }
  SoftRobotModel out = model;
  out.friction *= scales.friction;
  out.sma.max_force_n *= scales.force;
  out.sma.heating_s *= scales.heating;
  out.sma.cooling_s *= scales.cooling;
  out.material.bulk.youngs_modulus_pa *= scales.stiffness;
  out.material.bulk.damping_s *= scales.damping;
  return out;
}

bool CaterpillarShape::IsValid(std::string* error) const {
  std::ostringstream why;
  if (segments < 2 || segments > 64) {
    why << "segments must be 2 to 64 (got " << segments << ")";
  } else if (!(segment_length_m > 0 && gap_m > 0 && height_m > 0 && width_m > 0)) {
    why << "segment length, gap, height and width must be positive";
  } else if (!(neck_height_m > 0 && neck_height_m < height_m && neck_width_m > 0 && neck_width_m < width_m)) {
    why << "the neck must be positive and smaller than the segment's cross-section (got " << neck_width_m * 1e3
        << " x " << neck_height_m * 1e3 << " mm in " << width_m * 1e3 << " x " << height_m * 1e3 << " mm)";
  } else if (!(anchor_depth_m > 0 && anchor_depth_m < segment_length_m / 2)) {
    why << "anchor depth must be positive and under half a segment (got " << anchor_depth_m * 1e3 << " mm)";
  } else if (!(anchor_size_m > 0 && anchor_size_m <= (height_m - neck_height_m) / 2 + 1e-12 &&
               anchor_size_m <= (width_m - neck_width_m) / 2 + 1e-12)) {
    why << "anchor size must be positive and fit beside the neck (got " << anchor_size_m * 1e3 << " mm)";
  }
  if (error != nullptr) *error = why.str();
  return why.str().empty();
}

namespace {

void CheckShape(const CaterpillarShape& shape) {
  std::string error;
  if (!shape.IsValid(&error)) throw InputError("caterpillar: " + error);
}

double SegmentStart(const CaterpillarShape& s, int i) { return i * (s.segment_length_m + s.gap_m); }

}  // namespace

SurfaceMesh MakeCaterpillarSurface(const CaterpillarShape& s) {
  CheckShape(s);
  // One grid of cells; a cell is solid inside a segment, or in a gap's neck.
  std::vector<double> grid[3];
  for (int i = 0; i < s.segments; ++i) {
    grid[0].push_back(SegmentStart(s, i));
    grid[0].push_back(SegmentStart(s, i) + s.segment_length_m);
  }
  grid[1] = {-s.width_m / 2, -s.neck_width_m / 2, s.neck_width_m / 2, s.width_m / 2};
  grid[2] = {0.0, (s.height_m - s.neck_height_m) / 2, (s.height_m + s.neck_height_m) / 2, s.height_m};
  const int cells[3] = {static_cast<int>(grid[0].size()) - 1, 3, 3};
  auto solid = [&](int i, int j, int k) {
    if (i < 0 || j < 0 || k < 0 || i >= cells[0] || j >= cells[1] || k >= cells[2]) return false;
    return i % 2 == 0 || (j == 1 && k == 1);  // even x cells are segments, odd ones gaps
  };
  auto vertex = [&](int i, int j, int k) { return i + (cells[0] + 1) * (j + 4 * k); };

  // Every face between a solid and an empty cell, as two outward triangles.
  std::vector<Eigen::Vector3i> faces;
  for (int i = 0; i < cells[0]; ++i) {
    for (int j = 0; j < cells[1]; ++j) {
      for (int k = 0; k < cells[2]; ++k) {
        if (!solid(i, j, k)) continue;
        for (int axis = 0; axis < 3; ++axis) {
          for (int side = 0; side < 2; ++side) {
            int cell[3] = {i, j, k};
            cell[axis] += side == 0 ? -1 : 1;
            if (solid(cell[0], cell[1], cell[2])) continue;
            // Corners counter-clockwise about +axis: (b, c) = (0,0), (1,0), (1,1), (0,1).
            const int b = (axis + 1) % 3, c = (axis + 2) % 3;
            int corner[4];
            const int steps[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
            for (int q = 0; q < 4; ++q) {
              int at[3] = {i, j, k};
              at[axis] += side;
              at[b] += steps[q][0];
              at[c] += steps[q][1];
              corner[q] = vertex(at[0], at[1], at[2]);
            }
            if (side == 0) std::swap(corner[1], corner[3]);
            faces.emplace_back(corner[0], corner[1], corner[2]);
            faces.emplace_back(corner[0], corner[2], corner[3]);
          }
        }
      }
    }
  }

  // Keep the vertices the faces use.
  const int grid_vertices = (cells[0] + 1) * 4 * 4;
  std::vector<int> renumber(grid_vertices, -1);
  std::vector<Eigen::Vector3d> positions;
  for (const Eigen::Vector3i& f : faces) {
    for (int q = 0; q < 3; ++q) {
      const int v = f[q];
      if (renumber[v] >= 0) continue;
      renumber[v] = static_cast<int>(positions.size());
      const int i = v % (cells[0] + 1), j = (v / (cells[0] + 1)) % 4, k = v / (4 * (cells[0] + 1));
      positions.emplace_back(grid[0][i], grid[1][j], grid[2][k]);
    }
  }
  SurfaceMesh surface;
  surface.V.resize(static_cast<int>(positions.size()), 3);
  for (size_t v = 0; v < positions.size(); ++v) surface.V.row(v) = positions[v].transpose();
  surface.F.resize(static_cast<int>(faces.size()), 3);
  for (size_t f = 0; f < faces.size(); ++f) {
    for (int q = 0; q < 3; ++q) surface.F(f, q) = renumber[faces[f][q]];
  }
  return surface;
}

namespace {

Json Box(const Eigen::Vector3d& low, const Eigen::Vector3d& high) {
  return {{"min_m", {low.x(), low.y(), low.z()}}, {"max_m", {high.x(), high.y(), high.z()}}};
}

}  // namespace

Json CaterpillarRobotJson(const CaterpillarShape& s, const std::string& mesh_file) {
  CheckShape(s);
  // The anchors are the body's means over their boxes, so the boxes are the
  // anchors exactly; the leading edge's box reaches past the front face.
  const double tol = 1e-6;
  const double length = SegmentStart(s, s.segments - 1) + s.segment_length_m;
  Json muscles = Json::array();
  for (int g = 0; g + 1 < s.segments; ++g) {
    const double back_face = SegmentStart(s, g) + s.segment_length_m, front_face = SegmentStart(s, g + 1);
    const std::string group = "gap" + std::to_string(g + 1);
    for (const char* level : {"top", "bottom"}) {
      for (const char* side : {"left", "right"}) {
        // Left is +y for a robot facing +x.
        const double y_sign = std::string(side) == "left" ? 1 : -1;
        const double y_outer = y_sign * s.width_m / 2, y_inner = y_sign * (s.width_m / 2 - s.anchor_size_m);
        const double z_low = std::string(level) == "top" ? s.height_m - s.anchor_size_m : 0.0;
        const double z_high = std::string(level) == "top" ? s.height_m : s.anchor_size_m;
        const double y_low = std::min(y_outer, y_inner), y_high = std::max(y_outer, y_inner);
        muscles.push_back(
            {{"name", group + "_" + level + "_" + side},
             {"group", group},
             {"a", Box({back_face - s.anchor_depth_m, y_low, z_low}, {back_face, y_high, z_high})},
             {"b", Box({front_face, y_low, z_low}, {front_face + s.anchor_depth_m, y_high, z_high})}});
      }
    }
  }
  Json markers = Json::array();
  for (int i = 0; i < s.segments; ++i) {
    markers.push_back({{"name", "S" + std::to_string(i + 1)},
                       {"point_m", {SegmentStart(s, i) + s.segment_length_m / 2, 0.0, s.height_m}}});
  }
  markers.push_back({{"name", "HEAD"}, {"point_m", {length, 0.0, s.height_m / 2}}});

  Json robot;
  robot["format"] = "softlab.soft_robot/1";
  robot["name"] = "caterpillar";
  robot["mesh"] = mesh_file;
  robot["mesh_units"] = "m";
  robot["shape"] = {{"segments", s.segments},
                    {"segment_length_m", s.segment_length_m},
                    {"gap_m", s.gap_m},
                    {"height_m", s.height_m},
                    {"width_m", s.width_m},
                    {"neck_height_m", s.neck_height_m},
                    {"neck_width_m", s.neck_width_m}};
  // Dragon Skin 10 Medium (data/materials/dragon_skin_10_medium.json).
  robot["material"] = {{"name", "Dragon Skin 10 Medium"},
                       {"density_kg_m3", 1070.0},
                       {"youngs_modulus_pa", 169067.67563777525},
                       {"poisson_ratio", 0.45},
                       {"damping_s", 0.005},
                       {"pbd",
                        {{"stiffness", 0.4872549952713993},
                         {"damping_coefficient", 0.7016634696216022},
                         {"iterations", 64},
                         {"dt_s", 0.005}}}};
  const SmaParameters sma;
  robot["sma"] = {{"strain", sma.strain},
                  {"max_force_n", sma.max_force_n},
                  {"heating_s", sma.heating_s},
                  {"cooling_s", sma.cooling_s},
                  {"ramp", sma.ramp}};
  robot["ground"] = {{"friction", 0.8}};
  robot["muscles"] = muscles;
  robot["markers"] = markers;
  robot["leading_edge"] = Box({length - 0.001, -s.width_m, -0.001}, {length + tol, s.width_m, s.height_m + 0.001});
  robot["controller"] = Json::object();
  return robot;
}

}  // namespace softlab
