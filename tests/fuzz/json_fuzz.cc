// Fuzz target of the JSON files softlab reads: SOFTLAB_FUZZ_VARIANT is
// "material", "robot", "soft_robot" (its mesh is the bundled caterpillar's,
// found beside the origin), "genome" (of the bundled pneumatic robot),
// "soft_genome" (of the caterpillar), "reduced" (a reduced body of the
// caterpillar) or "checkpoint" (of the run described by
// CheckpointRun below). Genome files are read as best.json and as entry 2 of a
// hall of fame.

#include <cmath>
#include <cstring>

#include "fuzz_target.h"
#include "softlab/calib/material_file.h"
#include "softlab/evolve/evolution.h"
#include "softlab/evolve/gait_genome.h"
#include "softlab/evolve/soft_gait.h"
#include "softlab/sim/reduced_file.h"
#include "softlab/sim/robot.h"
#include "softlab/sim/soft_robot.h"

using namespace softlab;

namespace {

bool Is(const char* variant) { return std::strcmp(SOFTLAB_FUZZ_VARIANT, variant) == 0; }

const std::string kRobots = SOFTLAB_SOURCE_DIR "/data/robots/";

// The run the checkpoint seeds were written by (tests/fuzz/seeds/checkpoint).
EvolutionOptions CheckpointRun() {
  EvolutionOptions options;
  options.ga.population = 6;
  options.ga.generations = 2;
  options.ga.elites = 2;
  options.ga.seed = 11;
  options.problem = {{"robot", "fuzz"}, {"genes", 3}};
  return options;
}
constexpr size_t kCheckpointGenes = 3;

void CheckMaterial(const Material& m) {
  fuzz::Check(m.youngs_modulus_pa > 0 && m.density_kg_m3 > 0 && m.poisson_ratio > -1 && m.poisson_ratio < 0.5,
              "a material out of range read");
  // What softlab writes, it reads back the same.
  const Material back = ParseMaterialJson(MaterialJson(m), "round trip.json");
  auto same = [](double a, double b) { return a == b || (std::isnan(a) && std::isnan(b)); };
  fuzz::Check(same(back.youngs_modulus_pa, m.youngs_modulus_pa) && same(back.density_kg_m3, m.density_kg_m3) &&
                  same(back.poisson_ratio, m.poisson_ratio) && same(back.damping_s, m.damping_s) &&
                  back.has_pbd == m.has_pbd && same(back.pbd_stiffness, m.pbd_stiffness) &&
                  back.pbd_iterations == m.pbd_iterations,
              "the material round trip changed a value");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text = fuzz::Bytes(data, size);
  if (Is("material")) {
    fuzz::Run("input.json", [&] { CheckMaterial(ParseMaterialJson(text, "input.json")); });
  } else if (Is("robot")) {
    fuzz::Run("input.json", [&] {
      const RobotModel model = ParseRobotJson(text, "input.json");
      fuzz::Check(!model.bodies.empty() && model.total_mass_kg() > 0, "a robot without mass read");
    });
  } else if (Is("soft_robot")) {
    const std::string origin = kRobots + "fuzz.json";
    fuzz::Run(origin, [&] {
      const SoftRobotModel model = ParseSoftRobotJson(text, origin);
      fuzz::Check(!model.muscles.empty() && model.mesh.T.rows() > 0, "a soft robot without muscles or tets read");
    });
  } else if (Is("genome")) {
    static const RobotModel robot = ReadRobotFile(kRobots + "pneumatic.json");
    const bool best = fuzz::Run("input.json", [&] { ParseGenomeJson(text, "input.json", robot, 0); });
    const bool entry = fuzz::Run("input.json", [&] { ParseGenomeJson(text, "input.json", robot, 1); });
    fuzz::last_input_read = best || entry;
  } else if (Is("soft_genome")) {
    static const SoftRobotModel robot = ReadSoftRobotFile(kRobots + "caterpillar.json");
    const bool best = fuzz::Run("input.json", [&] { ParseSoftGenomeJson(text, "input.json", robot, 0); });
    const bool entry = fuzz::Run("input.json", [&] { ParseSoftGenomeJson(text, "input.json", robot, 1); });
    fuzz::last_input_read = best || entry;
  } else if (Is("reduced")) {
    static const SoftRobotModel robot = ReadSoftRobotFile(kRobots + "caterpillar.json");
    fuzz::Run("input.json", [&] {
      const ReducedFile file = ParseReducedJson(text, "input.json", robot);
      fuzz::Check(file.body && file.body->num_modes() >= 1 && file.body->full->num_nodes == robot.num_nodes(),
                  "a reduced body without modes read");
    });
  } else if (Is("checkpoint")) {
    static const EvolutionOptions options = CheckpointRun();
    fuzz::Run("input.json", [&] {
      const Checkpoint checkpoint = ParseCheckpoint(text, "input.json", options, kCheckpointGenes);
      fuzz::Check(static_cast<int>(checkpoint.population.size()) == options.ga.population,
                  "a checkpoint with the wrong population read");
    });
  }
  return 0;
}
