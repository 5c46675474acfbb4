#include "softlab/meshing/surface_io.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <unordered_map>
#include <vector>

#include "softlab/core/error.h"
#include "softlab/core/io.h"
#include "text_reader.h"

namespace softlab {
namespace {

// Accumulates vertices and triangles, checking indices as faces arrive.
class SoupBuilder {
 public:
  SoupBuilder(const std::string& path, double scale) : path_(path), scale_(scale) {}

  void AddVertex(double x, double y, double z, int line) {
    if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) {
      throw InputError(Located(path_, line, "vertex has a non-finite coordinate"));
    }
    positions_.insert(positions_.end(), {x * scale_, y * scale_, z * scale_});
  }

  int num_vertices() const { return static_cast<int>(positions_.size() / 3); }

  // A polygon of zero-based indices, fan-triangulated.
  void AddPolygon(const std::vector<long>& polygon, int line) {
    if (polygon.size() < 3) {
      throw InputError(Located(path_, line, "face has " + std::to_string(polygon.size()) +
                                                " vertices (at least 3 needed)"));
    }
    for (long index : polygon) {
      if (index < 0 || index >= num_vertices()) {
        throw InputError(Located(path_, line, "face refers to vertex " + std::to_string(index) +
                                                  " but there are " +
                                                  std::to_string(num_vertices())));
      }
    }
    for (size_t k = 1; k + 1 < polygon.size(); ++k) {
      triangles_.insert(triangles_.end(), {static_cast<int>(polygon[0]),
                                           static_cast<int>(polygon[k]),
                                           static_cast<int>(polygon[k + 1])});
    }
  }

  SurfaceMesh Finish() const {
    if (triangles_.empty()) throw InputError(Located(path_, 0, "no faces"));
    SurfaceMesh mesh;
    mesh.V = RowsFrom<3>(positions_);
    mesh.F = RowsFrom<3>(triangles_);
    return mesh;
  }

 private:
  std::string path_;
  double scale_;
  std::vector<double> positions_;
  std::vector<int> triangles_;
};

SurfaceMesh ReadObj(const std::string& path, const std::string& text, double scale) {
  LineReader reader(path, text);
  SoupBuilder soup(path, scale);
  std::vector<std::string> tokens;
  std::vector<long> polygon;
  while (reader.Next(&tokens)) {
    const std::string& key = tokens[0];
    if (key == "v") {
      if (tokens.size() < 4) {
        throw InputError(Located(path, reader.line(), "vertex needs 3 coordinates"));
      }
      soup.AddVertex(reader.ParseNumber(tokens[1], "coordinate"), reader.ParseNumber(tokens[2], "coordinate"),
                     reader.ParseNumber(tokens[3], "coordinate"), reader.line());
    } else if (key == "f") {
      polygon.clear();
      for (size_t k = 1; k < tokens.size(); ++k) {
        // "7", "7/1", "7//3", "7/1/3": the vertex is the first field.
        const std::string field = tokens[k].substr(0, tokens[k].find('/'));
        const long index = reader.ParseInteger(field, "face index");
        if (index == 0) throw InputError(Located(path, reader.line(), "face index 0 (OBJ counts from 1)"));
        polygon.push_back(index > 0 ? index - 1 : soup.num_vertices() + index);
      }
      soup.AddPolygon(polygon, reader.line());
    }
    // vt, vn, vp, g, o, s, l, usemtl, mtllib: not geometry of the solid.
  }
  return soup.Finish();
}

SurfaceMesh ReadOff(const std::string& path, const std::string& text, double scale) {
  LineReader reader(path, text);
  SoupBuilder soup(path, scale);
  std::vector<std::string> tokens;
  if (!reader.Next(&tokens) || tokens[0].size() < 3 ||
      tokens[0].compare(tokens[0].size() - 3, 3, "OFF") != 0) {
    throw InputError(Located(path, reader.line(), "not an OFF file (first word must be OFF)"));
  }
  tokens.erase(tokens.begin());
  if (tokens.empty() && !reader.Next(&tokens)) {
    throw InputError(Located(path, reader.line(), "missing vertex and face counts"));
  }
  if (tokens.size() < 2) throw InputError(Located(path, reader.line(), "missing face count"));
  const long num_vertices = reader.ParseInteger(tokens[0], "vertex count");
  const long num_faces = reader.ParseInteger(tokens[1], "face count");
  // Each vertex and face needs at least one line of a few bytes: no count may
  // exceed what the file can hold.
  const long most = static_cast<long>(text.size() / 2);
  if (num_vertices < 0 || num_faces < 0 || num_vertices > most || num_faces > most) {
    throw InputError(Located(path, reader.line(), "counts " + tokens[0] + " " + tokens[1] +
                                                      " do not fit a file of " +
                                                      std::to_string(text.size()) + " bytes"));
  }
  for (long v = 0; v < num_vertices; ++v) {
    if (!reader.Next(&tokens)) {
      throw InputError(Located(path, reader.line(), "file ends after " + std::to_string(v) +
                                                        " of " + std::to_string(num_vertices) +
                                                        " vertices"));
    }
    if (tokens.size() < 3) throw InputError(Located(path, reader.line(), "vertex needs 3 coordinates"));
    soup.AddVertex(reader.ParseNumber(tokens[0], "coordinate"), reader.ParseNumber(tokens[1], "coordinate"),
                   reader.ParseNumber(tokens[2], "coordinate"), reader.line());
  }
  std::vector<long> polygon;
  for (long f = 0; f < num_faces; ++f) {
    if (!reader.Next(&tokens)) {
      throw InputError(Located(path, reader.line(), "file ends after " + std::to_string(f) +
                                                        " of " + std::to_string(num_faces) +
                                                        " faces"));
    }
    const long count = reader.ParseInteger(tokens[0], "face size");
    if (count < 0 || static_cast<size_t>(count) + 1 > tokens.size()) {
      throw InputError(Located(path, reader.line(), "face lists " + tokens[0] +
                                                        " vertices but has " +
                                                        std::to_string(tokens.size() - 1)));
    }
    polygon.clear();
    for (long k = 1; k <= count; ++k) polygon.push_back(reader.ParseInteger(tokens[k], "face index"));
    soup.AddPolygon(polygon, reader.line());
  }
  return soup.Finish();
}

// STL has no shared vertices: identical positions are welded into one.
class Welder {
 public:
  explicit Welder(SoupBuilder* soup) : soup_(soup) {}
  long Add(const double p[3], int line) {
    const auto key = std::make_tuple(p[0], p[1], p[2]);
    auto found = index_.find(key);
    if (found != index_.end()) return found->second;
    soup_->AddVertex(p[0], p[1], p[2], line);
    const long index = soup_->num_vertices() - 1;
    index_.emplace(key, index);
    return index;
  }

 private:
  SoupBuilder* soup_;
  std::map<std::tuple<double, double, double>, long> index_;
};

uint32_t LittleUint32(const unsigned char* bytes) {
  return uint32_t(bytes[0]) | uint32_t(bytes[1]) << 8 | uint32_t(bytes[2]) << 16 |
         uint32_t(bytes[3]) << 24;
}

float LittleFloat(const unsigned char* bytes) {
  const uint32_t bits = LittleUint32(bytes);
  float value;
  std::memcpy(&value, &bits, sizeof(value));
  return value;
}

SurfaceMesh ReadStl(const std::string& path, const std::string& bytes, double scale) {
  SoupBuilder soup(path, scale);
  Welder welder(&soup);
  const auto* data = reinterpret_cast<const unsigned char*>(bytes.data());
  const bool sized_as_binary =
      bytes.size() >= 84 && bytes.size() == 84 + 50ull * LittleUint32(data + 80);
  if (sized_as_binary) {
    const uint32_t count = LittleUint32(data + 80);
    for (uint32_t t = 0; t < count; ++t) {
      const unsigned char* facet = data + 84 + 50ull * t;
      std::vector<long> triangle;
      for (int c = 0; c < 3; ++c) {
        double p[3];
        for (int k = 0; k < 3; ++k) p[k] = LittleFloat(facet + 12 + 12 * c + 4 * k);
        triangle.push_back(welder.Add(p, 0));
      }
      soup.AddPolygon(triangle, 0);
    }
    return soup.Finish();
  }
  if (bytes.compare(0, 5, "solid") != 0) {
    throw InputError(Located(path, 0, "neither ASCII STL (no 'solid') nor binary STL (size " +
                                          std::to_string(bytes.size()) +
                                          " bytes is not 84 + 50 x the triangle count)"));
  }
  LineReader reader(path, bytes);
  std::vector<std::string> tokens;
  std::vector<long> loop;
  while (reader.Next(&tokens)) {
    if (tokens[0] == "vertex") {
      if (tokens.size() < 4) throw InputError(Located(path, reader.line(), "vertex needs 3 coordinates"));
      double p[3];
      for (int k = 0; k < 3; ++k) p[k] = reader.ParseNumber(tokens[k + 1], "coordinate");
      loop.push_back(welder.Add(p, reader.line()));
    } else if (tokens[0] == "endloop") {
      soup.AddPolygon(loop, reader.line());
      loop.clear();
    }
  }
  return soup.Finish();
}

// PLY: header of elements and properties, then ASCII or binary records.
struct PlyProperty {
  std::string name;
  std::string type;        // scalar type, or the item type of a list
  std::string count_type;  // empty for scalars
};
struct PlyElement {
  std::string name;
  long count{0};
  std::vector<PlyProperty> properties;
};

int PlyTypeSize(const std::string& type) {
  if (type == "char" || type == "uchar" || type == "int8" || type == "uint8") return 1;
  if (type == "short" || type == "ushort" || type == "int16" || type == "uint16") return 2;
  if (type == "int" || type == "uint" || type == "float" || type == "int32" || type == "uint32" ||
      type == "float32")
    return 4;
  if (type == "double" || type == "float64") return 8;
  return 0;
}

class PlyBinary {
 public:
  PlyBinary(const std::string& path, const std::string& bytes, size_t offset, bool big_endian)
      : path_(path), bytes_(bytes), offset_(offset), big_endian_(big_endian) {}

  double Read(const std::string& type) {
    const int size = PlyTypeSize(type);
    if (offset_ + size > bytes_.size()) {
      throw InputError(Located(path_, 0, "file is truncated at byte " + std::to_string(offset_)));
    }
    unsigned char raw[8];
    std::memcpy(raw, bytes_.data() + offset_, size);
    offset_ += size;
    if (big_endian_) std::reverse(raw, raw + size);
    if (type == "float" || type == "float32") { float v; std::memcpy(&v, raw, 4); return v; }
    if (type == "double" || type == "float64") { double v; std::memcpy(&v, raw, 8); return v; }
    if (type == "char" || type == "int8") return static_cast<int8_t>(raw[0]);
    if (type == "uchar" || type == "uint8") return raw[0];
    if (type == "short" || type == "int16") { int16_t v; std::memcpy(&v, raw, 2); return v; }
    if (type == "ushort" || type == "uint16") { uint16_t v; std::memcpy(&v, raw, 2); return v; }
    if (type == "int" || type == "int32") { int32_t v; std::memcpy(&v, raw, 4); return v; }
    uint32_t v;
    std::memcpy(&v, raw, 4);
    return v;
  }
  size_t remaining() const { return bytes_.size() - offset_; }

 private:
  const std::string& path_;
  const std::string& bytes_;
  size_t offset_;
  bool big_endian_;
};

SurfaceMesh ReadPly(const std::string& path, const std::string& bytes, double scale) {
  const size_t header_end = bytes.find("end_header");
  if (bytes.compare(0, 3, "ply") != 0 || header_end == std::string::npos) {
    throw InputError(Located(path, 1, "not a PLY file (needs 'ply' ... 'end_header')"));
  }
  const size_t body = bytes.find('\n', header_end);
  LineReader header(path, bytes.substr(0, header_end));
  std::vector<std::string> tokens;
  std::string format;
  std::vector<PlyElement> elements;
  while (header.Next(&tokens)) {
    if (tokens[0] == "format" && tokens.size() >= 2) {
      format = tokens[1];
    } else if (tokens[0] == "element" && tokens.size() >= 3) {
      const long count = header.ParseInteger(tokens[2], "element count");
      if (count < 0 || static_cast<size_t>(count) > bytes.size()) {
        throw InputError(Located(path, header.line(), "element count " + tokens[2] +
                                                          " does not fit the file"));
      }
      elements.push_back({tokens[1], count, {}});
    } else if (tokens[0] == "property" && !elements.empty()) {
      PlyProperty property;
      if (tokens.size() >= 5 && tokens[1] == "list") {
        property = {tokens[4], tokens[3], tokens[2]};
      } else if (tokens.size() >= 3) {
        property = {tokens[2], tokens[1], ""};
      }
      if (PlyTypeSize(property.type) == 0 ||
          (!property.count_type.empty() && PlyTypeSize(property.count_type) == 0)) {
        throw InputError(Located(path, header.line(), "unknown property type"));
      }
      elements.back().properties.push_back(property);
    }
  }
  if (format != "ascii" && format != "binary_little_endian" && format != "binary_big_endian") {
    throw InputError(Located(path, 2, "unknown PLY format '" + format + "'"));
  }
  SoupBuilder soup(path, scale);
  std::vector<long> polygon;
  const bool ascii = format == "ascii";
  LineReader text(path, body == std::string::npos ? "" : bytes.substr(body + 1));
  PlyBinary binary(path, bytes, body == std::string::npos ? bytes.size() : body + 1,
                   format == "binary_big_endian");
  for (const PlyElement& element : elements) {
    for (long e = 0; e < element.count; ++e) {
      size_t next_token = 0;
      if (ascii && !text.Next(&tokens)) {
        throw InputError(Located(path, 0, "file ends inside element '" + element.name + "'"));
      }
      auto value = [&](const std::string& type) {
        if (!ascii) return binary.Read(type);
        if (next_token >= tokens.size()) {
          throw InputError(Located(path, header.line() + text.line() + 1, "too few values"));
        }
        return text.ParseNumber(tokens[next_token++], "value");
      };
      double xyz[3] = {NAN, NAN, NAN};
      polygon.clear();
      for (const PlyProperty& property : element.properties) {
        if (property.count_type.empty()) {
          const double v = value(property.type);
          if (property.name == "x") xyz[0] = v;
          if (property.name == "y") xyz[1] = v;
          if (property.name == "z") xyz[2] = v;
        } else {
          const double count = value(property.count_type);
          if (!(count >= 0 && count <= 1e6) || count != std::floor(count)) {
            throw InputError(Located(path, 0, "element '" + element.name + "': a list of " + FormatNumber(count) +
                                                  " items (a whole number up to 1e6 expected)"));
          }
          for (int k = 0; k < static_cast<int>(count); ++k) {
            const double index = value(property.type);
            if (property.name == "vertex_indices" || property.name == "vertex_index") {
              // Out of range here (NaN, fractions, beyond any vertex count) fails in AddPolygon.
              polygon.push_back(index >= 0 && index < 2147483648.0 && index == std::floor(index)
                                    ? static_cast<long>(index) : -1);
            }
          }
        }
      }
      if (element.name == "vertex") soup.AddVertex(xyz[0], xyz[1], xyz[2], 0);
      if (element.name == "face") soup.AddPolygon(polygon, 0);
    }
  }
  return soup.Finish();
}

}  // namespace

SurfaceFormat ParseSurfaceFormat(const std::string& name) {
  const std::string lower = AsciiLower(name);
  if (lower == "auto") return SurfaceFormat::kAuto;
  if (lower == "obj") return SurfaceFormat::kObj;
  if (lower == "off") return SurfaceFormat::kOff;
  if (lower == "stl") return SurfaceFormat::kStl;
  if (lower == "ply") return SurfaceFormat::kPly;
  throw InputError("unknown surface format '" + name + "' (expected obj, off, stl, ply or auto)");
}

SurfaceFormat SurfaceFormatOfPath(const std::string& path) {
  const size_t dot = path.find_last_of('.');
  const std::string extension = dot == std::string::npos ? "" : path.substr(dot + 1);
  try {
    const SurfaceFormat format = ParseSurfaceFormat(extension);
    if (format != SurfaceFormat::kAuto) return format;
  } catch (const InputError&) {
  }
  throw InputError(path + ": unknown surface extension '." + extension +
                   "' (expected .obj, .off, .stl or .ply, or give the format)");
}

SurfaceMesh ReadSurface(const std::string& path, SurfaceFormat format, double metres_per_unit) {
  if (format == SurfaceFormat::kAuto) format = SurfaceFormatOfPath(path);
  return ParseSurface(ReadFileBytes(path), path, format, metres_per_unit);
}

SurfaceMesh ParseSurface(const std::string& bytes, const std::string& path, SurfaceFormat format,
                         double metres_per_unit) {
  if (format == SurfaceFormat::kAuto) format = SurfaceFormatOfPath(path);
  RequireNonEmpty(bytes, path);
  switch (format) {
    case SurfaceFormat::kObj: return ReadObj(path, bytes, metres_per_unit);
    case SurfaceFormat::kOff: return ReadOff(path, bytes, metres_per_unit);
    case SurfaceFormat::kStl: return ReadStl(path, bytes, metres_per_unit);
    case SurfaceFormat::kPly: return ReadPly(path, bytes, metres_per_unit);
    case SurfaceFormat::kAuto: break;
  }
  throw InputError(path + ": no surface format");
}

std::string ObjText(const SurfaceMesh& surface, double metres_per_unit, const std::string& comment) {
  std::ostringstream out;
  out.precision(17);
  std::istringstream lines(comment);
  for (std::string line; std::getline(lines, line);) out << "# " << line << "\n";
  for (int v = 0; v < surface.V.rows(); ++v) {
    out << "v " << surface.V(v, 0) / metres_per_unit << " " << surface.V(v, 1) / metres_per_unit << " "
        << surface.V(v, 2) / metres_per_unit << "\n";
  }
  for (int f = 0; f < surface.F.rows(); ++f) {
    out << "f " << surface.F(f, 0) + 1 << " " << surface.F(f, 1) + 1 << " " << surface.F(f, 2) + 1 << "\n";
  }
  return out.str();
}

}  // namespace softlab
