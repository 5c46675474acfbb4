// Surface readers on files the test writes (a unit cube in every format) and on
// the real meshes in ../shared/data/meshes (skipped when that folder is absent).

#include "softlab/meshing/surface_io.h"

#include <gtest/gtest.h>
#include <Eigen/Geometry>
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <array>
#include <cstdint>
#include <cstring>
#include <fstream>

#include "common/shared_data.h"
#include "common/temp_folder.h"
#include "softlab/core/error.h"

namespace softlab {
namespace {

// Corners of the unit cube and its six outward quads (counter-clockwise seen from outside).
const double kCorners[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                               {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
const int kQuads[6][4] = {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4},
                          {2, 3, 7, 6}, {1, 2, 6, 5}, {0, 4, 7, 3}};

std::string Folder() {
  static const std::string folder = testing::MakeTempFolder("surface_test");
  return folder;
}

std::string Write(const std::string& name, const std::string& content) {
  const std::string path = Folder() + "/" + name;
  std::ofstream(path, std::ios::binary) << content;
  return path;
}

// Enclosed volume by the divergence theorem (m^3).
double Volume(const SurfaceMesh& mesh) {
  double volume = 0.0;
  for (int f = 0; f < mesh.F.rows(); ++f) {
    const Eigen::Vector3d a = mesh.V.row(mesh.F(f, 0)), b = mesh.V.row(mesh.F(f, 1)),
                          c = mesh.V.row(mesh.F(f, 2));
    volume += a.dot(b.cross(c)) / 6.0;
  }
  return volume;
}

void ExpectUnitCube(const SurfaceMesh& mesh, double scale = 1.0) {
  EXPECT_EQ(mesh.V.rows(), 8);
  EXPECT_EQ(mesh.F.rows(), 12);
  EXPECT_NEAR(Volume(mesh), scale * scale * scale, 1e-12);
}

std::string CubeObj() {
  std::string text = "# cube\no cube\n";
  for (const auto& p : kCorners) {
    text += "v " + std::to_string(p[0]) + " " + std::to_string(p[1]) + " " + std::to_string(p[2]) + "\n";
  }
  text += "vt 0 0\nvn 0 0 1\ng sides\n";
  for (const auto& q : kQuads) {
    // Negative (relative) indices and v/vt/vn fields.
    text += "f";
    for (int k : q) text += " " + std::to_string(k - 8) + "/1/1";
    text += "\n";
  }
  return text;
}

// Vertex lines ("x y z" + vertex_suffix) then "4 a b c d" face lines: the body
// OFF and ASCII PLY share.
std::string CubeVerticesAndQuads(const std::string& vertex_suffix) {
  std::string text;
  for (const auto& p : kCorners) {
    text += std::to_string(p[0]) + " " + std::to_string(p[1]) + " " + std::to_string(p[2]) + vertex_suffix + "\n";
  }
  for (const auto& q : kQuads) {
    text += "4 " + std::to_string(q[0]) + " " + std::to_string(q[1]) + " " + std::to_string(q[2]) +
            " " + std::to_string(q[3]) + "\n";
  }
  return text;
}

std::string CubeOff() { return "OFF\n# comment\n8 6 0\n" + CubeVerticesAndQuads(""); }

std::vector<std::array<int, 3>> CubeTriangles() {
  std::vector<std::array<int, 3>> triangles;
  for (const auto& q : kQuads) {
    triangles.push_back({q[0], q[1], q[2]});
    triangles.push_back({q[0], q[2], q[3]});
  }
  return triangles;
}

std::string CubeStlAscii() {
  std::string text = "solid cube\r\n";
  for (const auto& t : CubeTriangles()) {
    text += " facet normal 0 0 0\r\n  outer loop\r\n";
    for (int k : t) {
      text += "   vertex " + std::to_string(kCorners[k][0]) + " " + std::to_string(kCorners[k][1]) +
              " " + std::to_string(kCorners[k][2]) + "\r\n";
    }
    text += "  endloop\r\n endfacet\r\n";
  }
  return text + "endsolid cube\r\n";
}

std::string CubeStlBinary() {
  std::string bytes(80, ' ');
  bytes.replace(0, 5, "solid");  // many exporters start binary files with "solid" too
  const uint32_t count = 12;
  bytes.append(reinterpret_cast<const char*>(&count), 4);
  for (const auto& t : CubeTriangles()) {
    float record[12] = {0, 0, 0};
    for (int c = 0; c < 3; ++c) {
      for (int k = 0; k < 3; ++k) record[3 + 3 * c + k] = static_cast<float>(kCorners[t[c]][k]);
    }
    bytes.append(reinterpret_cast<const char*>(record), sizeof(record));
    bytes.append(2, '\0');
  }
  return bytes;
}

std::string PlyHeader(const std::string& format) {
  return "ply\nformat " + format +
         " 1.0\ncomment cube\nelement vertex 8\nproperty float x\nproperty float y\n"
         "property float z\nproperty uchar red\nelement face 6\n"
         "property list uchar int vertex_indices\nend_header\n";
}

std::string CubePlyAscii() { return PlyHeader("ascii") + CubeVerticesAndQuads(" 255"); }

template <typename T>
void Append(std::string* bytes, T value, bool big_endian) {
  char raw[sizeof(T)];
  std::memcpy(raw, &value, sizeof(T));
  if (big_endian) std::reverse(raw, raw + sizeof(T));
  bytes->append(raw, sizeof(T));
}

std::string CubePlyBinary(bool big_endian) {
  std::string bytes = PlyHeader(big_endian ? "binary_big_endian" : "binary_little_endian");
  for (const auto& p : kCorners) {
    for (int k = 0; k < 3; ++k) Append<float>(&bytes, static_cast<float>(p[k]), big_endian);
    Append<uint8_t>(&bytes, 255, big_endian);
  }
  for (const auto& q : kQuads) {
    Append<uint8_t>(&bytes, 4, big_endian);
    for (int k : q) Append<int32_t>(&bytes, k, big_endian);
  }
  return bytes;
}

TEST(SurfaceIoTest, ReadsTheCubeInEveryFormat) {
  ExpectUnitCube(ReadSurface(Write("cube.obj", CubeObj())));
  ExpectUnitCube(ReadSurface(Write("cube.off", CubeOff())));
  ExpectUnitCube(ReadSurface(Write("cube.stl", CubeStlAscii())));
  ExpectUnitCube(ReadSurface(Write("cube_binary.stl", CubeStlBinary())));
  ExpectUnitCube(ReadSurface(Write("cube.ply", CubePlyAscii())));
  ExpectUnitCube(ReadSurface(Write("cube_le.ply", CubePlyBinary(false))));
  ExpectUnitCube(ReadSurface(Write("cube_be.ply", CubePlyBinary(true))));
}

TEST(SurfaceIoTest, ScalesMillimetresToMetres) {
  ExpectUnitCube(ReadSurface(Write("cube_mm.obj", CubeObj()), SurfaceFormat::kObj, 1e-3), 1e-3);
  ExpectUnitCube(ReadSurface(Write("cube.txt", CubeOff()), SurfaceFormat::kOff));
}

std::string ErrorOf(const std::string& name, const std::string& content) {
  try {
    ReadSurface(Write(name, content));
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

TEST(SurfaceIoTest, BadInputNamesFileLineAndProblem) {
  const std::string folder = Folder();
  EXPECT_EQ(ErrorOf("empty.obj", ""), folder + "/empty.obj: file is empty");
  EXPECT_EQ(ErrorOf("bad.obj", "v 0 0 0\nv 1 x 0\n"),
            folder + "/bad.obj:2: coordinate 'x' is not a number");
  EXPECT_EQ(ErrorOf("short.obj", "v 0 0\n"), folder + "/short.obj:1: vertex needs 3 coordinates");
  EXPECT_EQ(ErrorOf("nan.obj", "v 0 nan 0\n"),
            folder + "/nan.obj:1: vertex has a non-finite coordinate");
  EXPECT_EQ(ErrorOf("range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n"),
            folder + "/range.obj:4: face refers to vertex 3 but there are 3");
  EXPECT_EQ(ErrorOf("line.obj", "v 0 0 0\nv 1 0 0\nf 1 2\n"),
            folder + "/line.obj:3: face has 2 vertices (at least 3 needed)");
  EXPECT_EQ(ErrorOf("nofaces.obj", "v 0 0 0\n"), folder + "/nofaces.obj: no faces");
  EXPECT_EQ(ErrorOf("huge.off", "OFF\n2000000000 1 0\n0 0 0\n"),
            folder + "/huge.off:2: counts 2000000000 1 do not fit a file of 25 bytes");
  EXPECT_EQ(ErrorOf("cut.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n"),
            folder + "/cut.off:4: file ends after 2 of 3 vertices");
  std::string truncated = CubeStlBinary();
  truncated.resize(truncated.size() - 10);
  truncated.replace(0, 5, "12345");  // neither "solid" nor the binary size
  EXPECT_NE(ErrorOf("cut.stl", truncated).find("neither ASCII STL"), std::string::npos);
  std::string cut_ply = CubePlyBinary(false);
  cut_ply.resize(cut_ply.size() - 7);
  EXPECT_NE(ErrorOf("cut.ply", cut_ply).find("file is truncated at byte"), std::string::npos);
  EXPECT_NE(ErrorOf("cube.step", "x").find("unknown surface extension '.step'"),
            std::string::npos);
  try {
    ReadSurface(folder + "/missing.obj");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "cannot read '" + folder + "/missing.obj': No such file or directory");
  }
}

TEST(SurfaceIoTest, ReadsTheSharedRealMeshes) {
  const std::string folder = testing::SharedDataDir("meshes");
  if (folder.empty()) GTEST_SKIP() << "../shared/data/meshes is absent: real-mesh test skipped";
  struct Case {
    const char* file;
    double scale;
  };
  for (const Case& c : {Case{"cube.off", 1}, Case{"sphere.off", 1}, Case{"elephant.off", 1},
                        Case{"fandisk.off", 1}, Case{"bunny.off", 1}, Case{"finger.stl", 1e-3},
                        Case{"cow.obj", 1}, Case{"pig.off", 1}, Case{"hedra_open.off", 1},
                        Case{"cube-ouvert.off", 1}}) {
    const SurfaceMesh mesh = ReadSurface(folder + "/" + c.file, SurfaceFormat::kAuto, c.scale);
    EXPECT_GT(mesh.F.rows(), 0) << c.file;
    EXPECT_TRUE(mesh.V.allFinite()) << c.file;
  }
  // The closed ones enclose a positive volume; the SOFA finger is a few cm^3.
  EXPECT_GT(Volume(ReadSurface(folder + "/elephant.off")), 0.0);
  const double finger = Volume(ReadSurface(folder + "/finger.stl", SurfaceFormat::kAuto, 1e-3));
  EXPECT_GT(std::abs(finger), 1e-6);
  EXPECT_LT(std::abs(finger), 1e-3);
}

}  // namespace
}  // namespace softlab
