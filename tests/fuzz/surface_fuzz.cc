// Fuzz target of the surface readers (OBJ, OFF, STL, PLY): SOFTLAB_FUZZ_VARIANT
// names the format. A surface that reads has finite positions and faces that
// index them, and survives a round trip through OBJ text unchanged.

#include "fuzz_target.h"
#include "softlab/meshing/surface_io.h"

using namespace softlab;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const SurfaceFormat format = ParseSurfaceFormat(SOFTLAB_FUZZ_VARIANT);
  const std::string origin = std::string("input.") + SOFTLAB_FUZZ_VARIANT;
  fuzz::Run(origin, [&] {
    const SurfaceMesh mesh = ParseSurface(fuzz::Bytes(data, size), origin, format);
    fuzz::Check(mesh.F.rows() > 0, "a surface without faces read");
    fuzz::Check(mesh.V.allFinite(), "a non-finite position read");
    fuzz::Check(mesh.F.minCoeff() >= 0 && mesh.F.maxCoeff() < mesh.V.rows(), "a face index out of range read");
    const SurfaceMesh back = ParseSurface(ObjText(mesh, 1.0, "round trip"), "round trip.obj", SurfaceFormat::kObj);
    fuzz::Check(back.V == mesh.V && back.F == mesh.F, "the OBJ round trip changed the surface");
  });
  return 0;
}
