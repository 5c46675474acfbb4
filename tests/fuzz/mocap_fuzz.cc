// Fuzz target of the motion-capture readers: SOFTLAB_FUZZ_VARIANT is "c3d",
// "nexus" (Vicon Nexus CSV) or "trace" (softlab's trace.csv). Trajectories
// that read are consistent in shape, and softlab's writers turn them into
// C3D and Nexus CSV that read back with the same markers and frames.

#include <cmath>
#include <cstring>

#include "fuzz_target.h"
#include "softlab/validate/mocap.h"
#include "softlab/validate/mocap_files.h"

using namespace softlab;

namespace {

MocapData Parse(const std::string& bytes, const std::string& origin) {
  if (std::strcmp(SOFTLAB_FUZZ_VARIANT, "c3d") == 0) return ParseC3d(bytes, origin);
  if (std::strcmp(SOFTLAB_FUZZ_VARIANT, "nexus") == 0) return ParseNexusCsv(bytes, origin);
  return ParseTraceCsv(bytes, origin);
}

void CheckShape(const MocapData& data) {
  const size_t markers = data.labels.size();
  fuzz::Check(std::isfinite(data.rate_hz) && data.rate_hz > 0, "a non-positive or non-finite rate read");
  fuzz::Check(data.descriptions.size() == markers && data.units.size() == markers,
              "descriptions or units do not match the markers");
  fuzz::Check(markers == 0 || data.positions.size() % markers == 0, "positions are not whole frames");
  fuzz::Check(data.residuals_m.size() == data.positions.size(), "residuals do not match the positions");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string origin = std::string("input.") + SOFTLAB_FUZZ_VARIANT;
  fuzz::Run(origin, [&] {
    const MocapData read = Parse(fuzz::Bytes(data, size), origin);
    CheckShape(read);
    MocapCsv(read);
    if (read.num_markers() == 0 || read.num_frames() == 0) return;
    const MocapData c3d = ParseC3d(C3dBytes(read, C3dWriteOptions()), "round trip.c3d");
    fuzz::Check(c3d.labels.size() == read.labels.size() && c3d.num_frames() == read.num_frames(),
                "the C3D round trip changed the markers or frames");
    const MocapData nexus = ParseNexusCsv(NexusCsv(read), "round trip.csv");
    fuzz::Check(nexus.labels.size() == read.labels.size() && nexus.num_frames() == read.num_frames(),
                "the Nexus CSV round trip changed the markers or frames");
  });
  return 0;
}
