#pragma once
// The trained reduced body's file, softlab.reduced/1: written by `softlab
// reduce`, read by `evolve --model reduced`, `replay` and the benches. It
// holds the modes (node-major, mode by mode) and the cubature, the training
// settings and what training measured, and the SHA-256 of the robot file, of
// its mesh and of its material's values (density, E, nu, damping) it was
// made from. ReadReducedFile refuses another mesh or material; the step, the
// ground's friction and the wires are the world's own (soft_world.h remakes
// the rest of the model for them).

#include <memory>
#include <string>

#include "softlab/core/json.h"
#include "softlab/sim/reduced_body.h"
#include "softlab/sim/soft_reduction.h"
#include "softlab/sim/soft_robot.h"

namespace softlab {

struct ReducedFile {
  std::shared_ptr<const ReducedBodyModel> body;
  std::string robot;  // the soft robot's name
  std::string robot_sha256, mesh_sha256, material_sha256;
  std::string material;  // the material's name, as the robot names it
  ReductionOptions training;
  int runs{0};
  ReductionReport report;
  bool has_check{false};
  ReducedComparison check;  // on the held-out wave (HeldOutActivity 0), when has_check
};

/// SHA-256 of the soft robot's bulk material values as JSON: what a reduced
/// body's modes and cubature were trained on.
std::string SoftMaterialSha256(const SoftRobotModel& model);

/// The file's JSON; `file.body` must be set.
Json ReducedFileJson(const ReducedFile& file);
void WriteReducedFile(const std::string& path, const ReducedFile& file);

/// Reads a reduced body for `model`: InputError naming the file and the field
/// for a malformed file, and for one made from another mesh or material (the
/// SHA-256 differ) or for another number of nodes. The body is made at the
/// training step with `model`'s friction.
ReducedFile ReadReducedFile(const std::string& path, const SoftRobotModel& model);
/// The same from the file's text; errors name `origin`.
ReducedFile ParseReducedJson(const std::string& text, const std::string& origin, const SoftRobotModel& model);

}  // namespace softlab
