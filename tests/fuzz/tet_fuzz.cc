// Fuzz target of the tet-mesh readers: SOFTLAB_FUZZ_VARIANT is "tetgen"
// (the .node text, a NUL byte, the .ele text), "tet", "medit", "vtk" or
// "gmsh". A mesh that reads has finite positions and tets that index them.

#include "fuzz_target.h"
#include "softlab/meshing/tet_io.h"

using namespace softlab;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const TetFormat format = ParseTetFormat(SOFTLAB_FUZZ_VARIANT);
  const std::string bytes = fuzz::Bytes(data, size);
  fuzz::Run("input.", [&] {
    TetMesh mesh;
    if (format == TetFormat::kTetgen) {
      const size_t split = std::min(bytes.find('\0'), bytes.size());
      mesh = ParseTetgen(bytes.substr(0, split), "input.node", bytes.substr(std::min(split + 1, bytes.size())),
                         "input.ele");
    } else {
      mesh = ParseTetMesh(bytes, std::string("input.") + SOFTLAB_FUZZ_VARIANT, format);
    }
    fuzz::Check(mesh.V.allFinite(), "a non-finite position read");
    if (mesh.T.rows() > 0) {
      fuzz::Check(mesh.T.minCoeff() >= 0 && mesh.T.maxCoeff() < mesh.V.rows(), "a tet index out of range read");
    }
  });
  return 0;
}
