// softlab reduce: a reduced body for a soft robot, trained on softlab-fem
// (sim/soft_reduction.h), checked against it on a held-out wave, and written
// as softlab.reduced/1 for `evolve --model reduced`, `replay` and `synthesize`.

#include <cmath>
#include <cstdio>
#include <iostream>

#include "commands.h"
#include "robot_flags.h"
#include "softlab/core/error.h"
#include "softlab/core/io.h"
#include "softlab/core/parallel.h"
#include "softlab/core/units.h"
#include "softlab/sim/reduced_file.h"

namespace softlab {

CommandRunner AddReduceCommand(CLI::App* app) {
  CLI::App* command = app->add_subcommand(
      "reduce", "Train a reduced body for a soft robot: softlab-fem runs under varied muscle activity, their "
                "principal components and an ECSW cubature of the elastic forces, checked against softlab-fem on a "
                "held-out wave (softlab.reduced/1, for evolve --model reduced --reduced FILE)");
  struct Args {
    RobotFlags robot;
    std::string output;
    ReductionOptions reduction;
    int runs{5};
    std::string seconds, dt, check{"5s"};
    int threads{0};
  };
  auto args = std::make_shared<Args>();
  args->robot.robot = "caterpillar";
  const ReductionOptions defaults;
  args->reduction = defaults;
  args->seconds = FormatNumber(defaults.seconds) + "s";
  args->dt = FormatNumber(defaults.dt_s * 1e3) + "ms";
  command->add_option("--robot", args->robot.robot, "a soft robot: a name in data/robots/ or a soft-robot JSON file")
      ->capture_default_str();
  command->add_option("--material", args->robot.material,
                      "material.json from softlab calibrate (default: the robot file's own material); the reduced "
                      "body serves only this material");
  command->add_option("-o,--output", args->output, "the reduced body (softlab.reduced/1, JSON)")->required();
  command->add_option("--modes", args->reduction.modes, "deformation modes kept (principal components)")
      ->capture_default_str();
  command->add_option("--ground-modes", args->reduction.ground_modes,
                      "and modes of the step's response to forces on the body's underside (what the snapshots' "
                      "components resolve last: the ground's small local deformation)")
      ->capture_default_str();
  command->add_option("--runs", args->runs,
                      "training runs: waves tail to head and head to tail, each wire alone, then random switching")
      ->capture_default_str();
  command->add_option("--seconds", args->seconds, "each training run, after 0.25 s of settling (s, ms)")
      ->capture_default_str();
  command->add_option("--dt", args->dt, "softlab-fem's step in training, and the reduced body's (s, ms)")
      ->capture_default_str();
  command->add_option("--stride", args->reduction.stride, "a snapshot every this many steps")->capture_default_str();
  command->add_option("--cubature-tolerance", args->reduction.cubature_tolerance,
                      "ECSW: the reduced elastic forces' relative error on the training shapes")
      ->capture_default_str();
  command->add_option("--max-elements", args->reduction.max_elements, "ECSW: cubature elements at most")
      ->capture_default_str();
  command->add_option("--seed", args->reduction.seed, "random switching runs")->capture_default_str();
  command->add_option("--check", args->check,
                      "then run both bodies on a held-out wave (0.35 s phases) for this long and print how far "
                      "apart they are (s, ms; 0 = no check)")
      ->capture_default_str();
  command->add_option("--threads", args->threads, "training runs at once (0 = all cores; the result is the same)")
      ->capture_default_str();

  return [args]() {
    CheckWritable(args->output);
    ReductionOptions options = args->reduction;
    options.seconds = ParseQuantity(args->seconds, Dimension::kTime, "--seconds");
    options.dt_s = ParseQuantity(args->dt, Dimension::kTime, "--dt");
    options.threads = ResolveThreadCount(args->threads);
    const double check = ParseQuantity(args->check, Dimension::kTime, "--check");
    if (!(check >= 0)) throw InputError("--check must be 0 or positive (got " + args->check + ")");
    std::string error;
    if (!options.IsValid(&error)) throw InputError("reduce: " + error);
    if (args->runs < 1) throw InputError("--runs must be at least 1 (got " + std::to_string(args->runs) + ")");
    if (!args->robot.IsSoft()) throw InputError("--robot: '" + args->robot.robot + "' is not a soft robot");
    std::string material;
    const SoftRobotModel model = args->robot.LoadSoftModel(&material);
    std::cerr << "reduce: robot '" << model.name << "' (" << model.num_nodes() << " nodes, " << model.mesh.T.rows()
              << " tets): " << args->runs << " softlab-fem runs of " << FormatNumber(options.seconds) << " s at "
              << FormatNumber(options.dt_s * 1e3) << " ms on " << options.threads << " threads\n";
    ReducedFile file;
    file.body = ReduceSoftRobot(model, options, args->runs, &file.report);
    file.robot = model.name;
    file.robot_sha256 = model.source_sha256;
    file.mesh_sha256 = model.mesh_sha256;
    file.material = material.empty() ? model.material.bulk.name : material;
    file.material_sha256 = SoftMaterialSha256(model);
    file.training = options;
    file.runs = args->runs;
    const ReductionReport& r = file.report;
    for (const std::string& failure : r.failures) std::cerr << "softlab: warning: training " << failure << "\n";
    char line[512];
    std::snprintf(line, sizeof(line),
                  "reduce: %d snapshots; %d modes capture %.6f of their energy, and %d modes of the underside's "
                  "response to the ground; ECSW cubature of %d of %d elements, training error %.2f%% (tolerance "
                  "%.2f%%); %.1f s\n",
                  r.snapshots, r.modes - r.ground_modes, r.energy_captured, r.ground_modes, r.elements,
                  static_cast<int>(model.mesh.T.rows()),
                  100 * r.cubature_error, 100 * options.cubature_tolerance, r.seconds);
    std::cout << line;
    if (check > 0) {
      file.has_check = true;
      file.check = CompareWithFull(model, file.body, [&](double t) { return HeldOutActivity(model, 0, t); }, check);
      const ReducedComparison& c = file.check;
      if (!c.failure.empty()) std::cerr << "softlab: warning: the reduced body failed the check: " << c.failure << "\n";
      std::snprintf(line, sizeof(line),
                    "reduce: check, %s s of a held-out wave: markers %.3f mm RMS (largest %.3f mm) from softlab-fem; "
                    "centre-of-mass travel %+.3f mm on softlab-fem, %+.3f mm reduced; leading edge %+.3f / %+.3f mm; "
                    "%.0f / %.0f steps/s (%.1fx)\n",
                    FormatNumber(c.seconds).c_str(), c.marker_rms_m * 1e3, c.marker_max_m * 1e3, c.com_full_m * 1e3,
                    c.com_reduced_m * 1e3, c.lead_full_m * 1e3, c.lead_reduced_m * 1e3, c.full_steps_per_s,
                    c.reduced_steps_per_s, c.reduced_steps_per_s / c.full_steps_per_s);
      std::cout << line;
    }
    WriteReducedFile(args->output, file);
    std::cout << "reduce: -> " << args->output << " (evolve --model reduced --reduced " << args->output << ")\n";
    return 0;
  };
}

}  // namespace softlab
