#include "softlab/meshing/tet_io.h"

#include "softlab/meshing/embedding.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <unordered_map>
#include <vector>

#include "softlab/core/error.h"
#include "softlab/core/io.h"
#include "text_reader.h"

namespace softlab {
namespace {

std::string Stem(const std::string& path) {
  const size_t dot = path.find_last_of('.');
  const size_t slash = path.find_last_of('/');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return path;
  return path.substr(0, dot);
}

// Coordinates of vertex v in output units, space-separated.
std::string Point(const TetMesh& mesh, int v, double metres_per_unit) {
  return FormatNumber(mesh.V(v, 0) / metres_per_unit) + " " +
         FormatNumber(mesh.V(v, 1) / metres_per_unit) + " " +
         FormatNumber(mesh.V(v, 2) / metres_per_unit);
}

std::string Indices(const int* begin, int count, int base) {
  std::string out;
  for (int k = 0; k < count; ++k) {
    if (k > 0) out += ' ';
    out += std::to_string(begin[k] + base);
  }
  return out;
}

std::string Row(const Eigen::MatrixX4i& T, int t, int base) {
  const int corners[4] = {T(t, 0), T(t, 1), T(t, 2), T(t, 3)};
  return Indices(corners, 4, base);
}

std::string Row(const Eigen::MatrixX3i& F, int f, int base) {
  const int corners[3] = {F(f, 0), F(f, 1), F(f, 2)};
  return Indices(corners, 3, base);
}

void WriteTetgen(const TetMesh& mesh, const std::string& path, double unit) {
  const std::string stem = Stem(path);
  const Eigen::MatrixX3i faces = BoundaryFaces(mesh.T);
  // Bullet's reader takes no comments and uses the indices as they are: 0-based.
  std::string node = std::to_string(mesh.V.rows()) + " 3 0 0\n";
  for (int v = 0; v < mesh.V.rows(); ++v) node += std::to_string(v) + " " + Point(mesh, v, unit) + "\n";
  std::string ele = std::to_string(mesh.T.rows()) + " 4 0\n";
  for (int t = 0; t < mesh.T.rows(); ++t) ele += std::to_string(t) + " " + Row(mesh.T, t, 0) + "\n";
  std::string face = std::to_string(faces.rows()) + " 0\n";
  for (int f = 0; f < faces.rows(); ++f) face += std::to_string(f) + " " + Row(faces, f, 0) + "\n";
  for (const char* extension : {".node", ".ele", ".face"}) CheckWritable(stem + extension);
  WriteFileAtomic(stem + ".node", node);
  WriteFileAtomic(stem + ".ele", ele);
  WriteFileAtomic(stem + ".face", face);
}

std::string TetText(const TetMesh& mesh, const TetWriteOptions& options) {
  std::string out =
      "# softlab tet mesh: v x y z; t a b c d (0-based);"
      " l tet w0 w1 w2 w3 embeds render vertex i (i-th l line) in a tet\n";
  for (int v = 0; v < mesh.V.rows(); ++v) out += "v " + Point(mesh, v, options.metres_per_unit) + "\n";
  for (int t = 0; t < mesh.T.rows(); ++t) out += "t " + Row(mesh.T, t, 0) + "\n";
  if (options.render != nullptr) {
    const TetCoordinates embedding = LocateInTets(mesh, options.render->V);
    for (int p = 0; p < embedding.tet.size(); ++p) {
      out += "l " + std::to_string(embedding.tet(p));
      for (int c = 0; c < 4; ++c) out += " " + FormatNumber(embedding.weights(p, c));
      out += "\n";
    }
  }
  return out;
}

std::string MeditText(const TetMesh& mesh, double unit) {
  const Eigen::MatrixX3i faces = BoundaryFaces(mesh.T);
  std::string out = "MeshVersionFormatted 1\nDimension 3\nVertices\n" + std::to_string(mesh.V.rows()) + "\n";
  for (int v = 0; v < mesh.V.rows(); ++v) out += Point(mesh, v, unit) + " 0\n";
  out += "Tetrahedra\n" + std::to_string(mesh.T.rows()) + "\n";
  for (int t = 0; t < mesh.T.rows(); ++t) out += Row(mesh.T, t, 1) + " 1\n";
  out += "Triangles\n" + std::to_string(faces.rows()) + "\n";
  for (int f = 0; f < faces.rows(); ++f) out += Row(faces, f, 1) + " 1\n";
  return out + "End\n";
}

std::string VtkText(const TetMesh& mesh, double unit) {
  // One point and one cell per line, as Bullet's CreateFromVtkFile reads it.
  std::string out = "# vtk DataFile Version 2.0\nsoftlab tet mesh\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS " +
                    std::to_string(mesh.V.rows()) + " double\n";
  for (int v = 0; v < mesh.V.rows(); ++v) out += Point(mesh, v, unit) + "\n";
  out += "CELLS " + std::to_string(mesh.T.rows()) + " " + std::to_string(5 * mesh.T.rows()) + "\n";
  for (int t = 0; t < mesh.T.rows(); ++t) out += "4 " + Row(mesh.T, t, 0) + "\n";
  out += "CELL_TYPES " + std::to_string(mesh.T.rows()) + "\n";
  for (int t = 0; t < mesh.T.rows(); ++t) out += "10\n";
  return out;
}

std::string GmshText(const TetMesh& mesh, double unit) {
  const Eigen::MatrixX3i faces = BoundaryFaces(mesh.T);
  std::string out = "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n" + std::to_string(mesh.V.rows()) + "\n";
  for (int v = 0; v < mesh.V.rows(); ++v) out += std::to_string(v + 1) + " " + Point(mesh, v, unit) + "\n";
  out += "$EndNodes\n$Elements\n" + std::to_string(faces.rows() + mesh.T.rows()) + "\n";
  int id = 0;
  // Boundary triangles (type 2, physical 2), then tets (type 4, physical 1).
  for (int f = 0; f < faces.rows(); ++f) out += std::to_string(++id) + " 2 2 2 1 " + Row(faces, f, 1) + "\n";
  for (int t = 0; t < mesh.T.rows(); ++t) out += std::to_string(++id) + " 4 2 1 1 " + Row(mesh.T, t, 1) + "\n";
  return out + "$EndElements\n";
}

// Builds a mesh from parsed arrays, checking every index.
class TetBuilder {
 public:
  TetBuilder(const std::string& path, double scale) : path_(path), scale_(scale) {}

  void Vertex(const LineReader& reader, const std::vector<std::string>& tokens, size_t first) {
    if (tokens.size() < first + 3) reader.Fail("vertex needs 3 coordinates");
    for (size_t k = 0; k < 3; ++k) {
      const double value = reader.ParseNumber(tokens[first + k], "coordinate");
      if (!std::isfinite(value)) reader.Fail("vertex has a non-finite coordinate");
      positions_.push_back(value * scale_);
    }
  }

  // A tet from tokens[first..first+3], `base`-based; `line` is where it was read.
  void Tet(const LineReader& reader, const std::vector<std::string>& tokens, size_t first, int base,
           int line = -1) {
    if (tokens.size() < first + 4) reader.Fail("tet needs 4 vertex indices");
    for (size_t k = 0; k < 4; ++k) {
      const long index = reader.ParseInteger(tokens[first + k], "vertex index") - base;
      if (index < 0) reader.Fail("vertex index " + tokens[first + k] + " is below " + std::to_string(base));
      if (index > std::numeric_limits<int>::max()) reader.Fail("vertex index " + tokens[first + k] + " is too large");
      tets_.push_back(static_cast<int>(index));
    }
    lines_.push_back(line >= 0 ? line : reader.line());
  }

  // Counts a header promises, checked against the bytes that could hold them.
  static void CheckCount(const LineReader& reader, long count, size_t file_bytes, const char* what) {
    if (count < 0 || static_cast<size_t>(count) > file_bytes / 2) {
      reader.Fail(std::string(what) + " count " + std::to_string(count) + " does not fit a file of " +
                  std::to_string(file_bytes) + " bytes");
    }
  }

  TetMesh Finish() const {
    const long num_vertices = static_cast<long>(positions_.size() / 3);
    for (size_t i = 0; i < tets_.size(); ++i) {
      if (tets_[i] >= num_vertices) {
        throw InputError(Located(path_, lines_[i / 4], "tet refers to vertex " + std::to_string(tets_[i]) +
                                                           " but there are " + std::to_string(num_vertices)));
      }
    }
    if (tets_.empty()) throw InputError(Located(path_, 0, "no tetrahedra"));
    TetMesh mesh;
    mesh.V = RowsFrom<3>(positions_);
    mesh.T = RowsFrom<4>(tets_);
    return mesh;
  }

 private:
  std::string path_;
  double scale_;
  std::vector<double> positions_;
  std::vector<int> tets_;
  std::vector<int> lines_;
};

TetMesh ReadTetText(const std::string& path, const std::string& text, double scale) {
  TetBuilder builder(path, scale);
  LineReader reader(path, text);
  std::vector<std::string> tokens;
  while (reader.Next(&tokens)) {
    if (tokens[0] == "v") builder.Vertex(reader, tokens, 1);
    else if (tokens[0] == "t") builder.Tet(reader, tokens, 1, 0);
    else if (tokens[0] != "l") reader.Fail("unknown line '" + tokens[0] + "' (expected v, t or l)");
  }
  return builder.Finish();
}

TetMesh ReadMedit(const std::string& path, const std::string& text, double scale) {
  TetBuilder builder(path, scale);
  LineReader reader(path, text);
  std::vector<std::string> tokens;
  auto count_after = [&](const char* section) {
    if (tokens.size() >= 2) return reader.ParseInteger(tokens[1], section);
    if (!reader.Next(&tokens)) reader.Fail(std::string("missing count after ") + section);
    return reader.ParseInteger(tokens[0], section);
  };
  while (reader.Next(&tokens)) {
    const std::string keyword = tokens[0];
    if (keyword == "Vertices" || keyword == "Tetrahedra" || keyword == "Triangles" || keyword == "Edges" ||
        keyword == "Corners" || keyword == "Ridges" || keyword == "RequiredVertices") {
      const long count = count_after(keyword.c_str());
      TetBuilder::CheckCount(reader, count, text.size(), keyword.c_str());
      for (long i = 0; i < count; ++i) {
        if (!reader.Next(&tokens)) reader.Fail("file ends inside " + keyword);
        if (keyword == "Vertices") builder.Vertex(reader, tokens, 0);
        if (keyword == "Tetrahedra") builder.Tet(reader, tokens, 0, 1);
      }
    } else if (keyword == "End") {
      break;
    }
  }
  return builder.Finish();
}

TetMesh ReadVtk(const std::string& path, const std::string& text, double scale) {
  TetBuilder builder(path, scale);
  LineReader reader(path, text);
  std::vector<std::string> tokens;
  std::vector<std::vector<std::string>> cells;
  std::vector<int> cell_lines;
  std::vector<int> types;
  std::vector<std::string> sections;  // POINTS, CELLS, CELL_TYPES: one of each
  while (reader.Next(&tokens)) {
    if (tokens[0] == "POINTS" || tokens[0] == "CELLS" || tokens[0] == "CELL_TYPES") {
      if (std::find(sections.begin(), sections.end(), tokens[0]) != sections.end()) {
        reader.Fail("a second " + tokens[0] + " section (one unstructured grid per file is supported)");
      }
      sections.push_back(tokens[0]);
    }
    if (tokens[0] == "POINTS") {
      if (tokens.size() < 2) reader.Fail("POINTS needs a count");
      const long count = reader.ParseInteger(tokens[1], "point count");
      TetBuilder::CheckCount(reader, count, text.size(), "point");
      // Points may wrap across lines: gather 3 x count numbers.
      std::vector<std::string> numbers;
      while (static_cast<long>(numbers.size()) < 3 * count) {
        if (!reader.Next(&tokens)) reader.Fail("file ends inside POINTS");
        numbers.insert(numbers.end(), tokens.begin(), tokens.end());
      }
      for (long p = 0; p < count; ++p) {
        builder.Vertex(reader, {numbers[3 * p], numbers[3 * p + 1], numbers[3 * p + 2]}, 0);
      }
    } else if (tokens[0] == "CELLS") {
      if (tokens.size() < 2) reader.Fail("CELLS needs a count");
      const long count = reader.ParseInteger(tokens[1], "cell count");
      TetBuilder::CheckCount(reader, count, text.size(), "cell");
      for (long c = 0; c < count; ++c) {
        if (!reader.Next(&tokens)) reader.Fail("file ends inside CELLS");
        cells.push_back(tokens);
        cell_lines.push_back(reader.line());
      }
    } else if (tokens[0] == "CELL_TYPES") {
      const long count = tokens.size() >= 2 ? reader.ParseInteger(tokens[1], "cell type count") : 0;
      if (count != static_cast<long>(cells.size())) reader.Fail("CELL_TYPES count differs from CELLS");
      for (long c = 0; c < count; ++c) {
        if (!reader.Next(&tokens)) reader.Fail("file ends inside CELL_TYPES");
        types.push_back(static_cast<int>(reader.ParseInteger(tokens[0], "cell type")));
      }
    }
  }
  // Tets (type 10) only; other cells (boundary triangles, for example) are skipped.
  for (size_t c = 0; c < cells.size(); ++c) {
    const bool is_tet = types.empty() ? cells[c][0] == "4" : types[c] == 10;
    if (!is_tet) continue;
    if (cells[c].size() != 5) {
      throw InputError(Located(path, cell_lines[c], "tet cell needs 4 vertex indices"));
    }
    builder.Tet(reader, cells[c], 1, 0, cell_lines[c]);
  }
  return builder.Finish();
}

TetMesh ReadGmsh(const std::string& path, const std::string& text, double scale) {
  TetBuilder builder(path, scale);
  LineReader reader(path, text);
  std::vector<std::string> tokens;
  std::unordered_map<long, int> node_index;  // Gmsh node id -> 0-based index
  while (reader.Next(&tokens)) {
    if (tokens[0] == "$MeshFormat") {
      if (!reader.Next(&tokens) || tokens.empty() || tokens[0].rfind("2.", 0) != 0) {
        reader.Fail("only Gmsh ASCII format 2.x is supported");
      }
      if (tokens.size() >= 2 && tokens[1] != "0") reader.Fail("binary Gmsh files are not supported");
    } else if (tokens[0] == "$Nodes") {
      if (!reader.Next(&tokens)) reader.Fail("missing node count");
      const long count = reader.ParseInteger(tokens[0], "node count");
      TetBuilder::CheckCount(reader, count, text.size(), "node");
      for (long v = 0; v < count; ++v) {
        if (!reader.Next(&tokens)) reader.Fail("file ends inside $Nodes");
        node_index[reader.ParseInteger(tokens[0], "node id")] = static_cast<int>(v);
        builder.Vertex(reader, tokens, 1);
      }
    } else if (tokens[0] == "$Elements") {
      if (!reader.Next(&tokens)) reader.Fail("missing element count");
      const long count = reader.ParseInteger(tokens[0], "element count");
      TetBuilder::CheckCount(reader, count, text.size(), "element");
      for (long e = 0; e < count; ++e) {
        if (!reader.Next(&tokens)) reader.Fail("file ends inside $Elements");
        if (tokens.size() < 3) reader.Fail("element line too short");
        if (reader.ParseInteger(tokens[1], "element type") != 4) continue;  // tets only
        const long num_tags = reader.ParseInteger(tokens[2], "tag count");
        if (num_tags < 0 || tokens.size() != static_cast<size_t>(3 + num_tags + 4)) {
          reader.Fail("tet element needs " + std::to_string(num_tags) + " tags and 4 nodes");
        }
        std::vector<std::string> corners;
        for (int k = 0; k < 4; ++k) {
          const long id = reader.ParseInteger(tokens[3 + num_tags + k], "node id");
          const auto found = node_index.find(id);
          if (found == node_index.end()) reader.Fail("tet refers to unknown node " + std::to_string(id));
          corners.push_back(std::to_string(found->second));
        }
        builder.Tet(reader, corners, 0, 0);
      }
    }
  }
  return builder.Finish();
}

}  // namespace

TetFormat ParseTetFormat(const std::string& name) {
  const std::string lower = AsciiLower(name);
  if (lower == "auto") return TetFormat::kAuto;
  if (lower == "tetgen" || lower == "node" || lower == "ele") return TetFormat::kTetgen;
  if (lower == "tet" || lower == "physx") return TetFormat::kTet;
  if (lower == "mesh" || lower == "medit") return TetFormat::kMedit;
  if (lower == "vtk") return TetFormat::kVtk;
  if (lower == "msh" || lower == "gmsh") return TetFormat::kGmsh;
  throw InputError("unknown tet-mesh format '" + name + "' (expected tetgen, tet, mesh, vtk, msh or auto)");
}

TetFormat TetFormatOfPath(const std::string& path) {
  const size_t dot = path.find_last_of('.');
  const std::string extension = dot == std::string::npos ? "" : path.substr(dot + 1);
  if (!extension.empty() && AsciiLower(extension) != "auto") {
    try {
      return ParseTetFormat(extension);
    } catch (const InputError&) {
    }
  }
  throw InputError(path + ": unknown tet-mesh extension '." + extension +
                   "' (expected .node, .tet, .mesh, .vtk or .msh, or give the format)");
}

void WriteTetMesh(const TetMesh& mesh, const std::string& path, TetFormat format,
                  const TetWriteOptions& options) {
  if (format == TetFormat::kAuto) format = TetFormatOfPath(path);
  const double unit = options.metres_per_unit;
  switch (format) {
    case TetFormat::kTetgen: WriteTetgen(mesh, path, unit); return;
    case TetFormat::kTet: WriteFileAtomic(path, TetText(mesh, options)); return;
    case TetFormat::kMedit: WriteFileAtomic(path, MeditText(mesh, unit)); return;
    case TetFormat::kVtk: WriteFileAtomic(path, VtkText(mesh, unit)); return;
    case TetFormat::kGmsh: WriteFileAtomic(path, GmshText(mesh, unit)); return;
    case TetFormat::kAuto: break;
  }
}

TetMesh ReadTetMesh(const std::string& path, TetFormat format, double metres_per_unit) {
  if (format == TetFormat::kAuto) format = TetFormatOfPath(path);
  if (format == TetFormat::kTetgen) {
    const std::string stem = Stem(path);
    return ParseTetgen(ReadFileBytes(stem + ".node"), stem + ".node", ReadFileBytes(stem + ".ele"), stem + ".ele",
                       metres_per_unit);
  }
  return ParseTetMesh(ReadFileBytes(path), path, format, metres_per_unit);
}

TetMesh ParseTetMesh(const std::string& text, const std::string& path, TetFormat format, double metres_per_unit) {
  if (format == TetFormat::kAuto) format = TetFormatOfPath(path);
  RequireNonEmpty(text, path);
  switch (format) {
    case TetFormat::kTet: return ReadTetText(path, text, metres_per_unit);
    case TetFormat::kMedit: return ReadMedit(path, text, metres_per_unit);
    case TetFormat::kVtk: return ReadVtk(path, text, metres_per_unit);
    case TetFormat::kGmsh: return ReadGmsh(path, text, metres_per_unit);
    case TetFormat::kTetgen: throw InputError(path + ": TetGen meshes are two files; read them with ParseTetgen");
    case TetFormat::kAuto: break;
  }
  throw InputError(path + ": no tet-mesh format");
}

// .node: "<n> <dim> <attributes> <markers>", then "<i> x y z ...". The first
// index (0 or 1) is the file's base, as TetGen itself reads it.
TetMesh ParseTetgen(const std::string& node_text, const std::string& node_path, const std::string& ele_text,
                    const std::string& ele_path, double scale) {
  TetBuilder builder(ele_path, scale);  // its errors are about tets
  std::vector<std::string> tokens;
  RequireNonEmpty(node_text, node_path);
  LineReader node(node_path, node_text);
  if (!node.Next(&tokens)) node.Fail("missing header");
  const long num_nodes = node.ParseInteger(tokens[0], "node count");
  TetBuilder::CheckCount(node, num_nodes, node_text.size(), "node");
  int base = 0;
  for (long v = 0; v < num_nodes; ++v) {
    if (!node.Next(&tokens)) node.Fail("file ends after " + std::to_string(v) + " of " + std::to_string(num_nodes) + " nodes");
    const long index = node.ParseInteger(tokens[0], "node index");
    if (v == 0 && index != 0 && index != 1) node.Fail("the first node index is " + tokens[0] + " (TetGen counts from 0 or 1)");
    if (v == 0) base = static_cast<int>(index);
    if (index != v + base) node.Fail("node index " + tokens[0] + " out of order (expected " + std::to_string(v + base) + ")");
    builder.Vertex(node, tokens, 1);
  }
  RequireNonEmpty(ele_text, ele_path);
  LineReader ele(ele_path, ele_text);
  if (!ele.Next(&tokens)) ele.Fail("missing header");
  const long num_tets = ele.ParseInteger(tokens[0], "tet count");
  TetBuilder::CheckCount(ele, num_tets, ele_text.size(), "tet");
  if (tokens.size() >= 2 && ele.ParseInteger(tokens[1], "nodes per tet") != 4) ele.Fail("only 4-node tets are supported");
  for (long t = 0; t < num_tets; ++t) {
    if (!ele.Next(&tokens)) ele.Fail("file ends after " + std::to_string(t) + " of " + std::to_string(num_tets) + " tets");
    builder.Tet(ele, tokens, 1, base);
  }
  return builder.Finish();
}

}  // namespace softlab
